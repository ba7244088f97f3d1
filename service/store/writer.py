"""Group commit of samples: one writer thread inserts what concurrent requests queued, in one
transaction, and hands each request its ids once committed (so responses only name durable rows).

Requests wait on a future (``asyncio.wrap_future`` in async endpoints), never on the write lock,
so the event loop is not blocked while another thread writes.

On SQLite the rows go in as multi-row ``INSERT ... VALUES (...), (...)`` statements through the
driver, with the JSON columns encoded by orjson: a request's 16 rows cost ~285 us by SQLAlchemy
Core, ~130 us by the driver's executemany and ~95 us as one statement. One statement is also one
``sqlite3_step``, so the thread gives up and retakes the GIL once per statement, not once per row:
under load the event loop and this thread took turns at the GIL after every row (executemany's
16 rows: 1.8-2.4 ms of wall time beside a busy thread, one statement 0.7 ms). The ids follow from
``last_insert_rowid()``: inside one write transaction SQLite gives each new row of a rowid table
the largest rowid plus one, so a batch's ids are consecutive. Other databases use SQLAlchemy
Core's INSERT ... RETURNING.
"""

from __future__ import annotations

import logging
import queue
import sqlite3
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Any

import orjson
from sqlalchemy import insert
from sqlalchemy.engine import Connection
from sqlalchemy.exc import IntegrityError

from .db import Database, json_dumps
from .idempotency import IdempotentRequest, KeyTaken, find, lookup, save
from .tables import SampleRow, utcnow

__all__ = ["SampleWriter"]

log = logging.getLogger("execplain.store")
_STOP = object()
MAX_BATCH_ROWS = 5000
ROWS_PER_STATEMENT = 256  # rows per multi-row INSERT on SQLite, within the build's bound on host parameters
_JSON_COLUMNS = frozenset(("context", "parameters", "reasons", "violated", "explanation"))


def _json(value: Any) -> str:
    """A JSON column's text, as SQLAlchemy's JSON type writes it (None as JSON null)."""
    try:
        return orjson.dumps(value, option=orjson.OPT_SERIALIZE_NUMPY).decode()
    except TypeError:
        return json_dumps(value)


def insert_sqlite(conn: Connection, rows: Sequence[dict[str, Any]]) -> list[int]:
    """Insert sample rows on SQLite by multi-row INSERT statements through the driver; their ids, in order."""
    table = SampleRow.metadata.tables[SampleRow.__tablename__]
    columns = [c for c in table.columns if c.name != "id"]
    to_db = table.c.created_at.type.bind_processor(conn.dialect)  # UTCDateTime then SQLite's text format
    stamp = to_db(utcnow()) if to_db is not None else utcnow()
    contexts: dict[int, str] = {}  # one request's rows share its context object

    def value(row: dict[str, Any], name: str) -> Any:
        if name == "created_at":
            return stamp
        v = row.get(name)
        if name == "context":
            key = id(v)
            if key not in contexts:
                contexts[key] = _json(v)
            return contexts[key]
        return _json(v) if name in _JSON_COLUMNS else v

    names = [c.name for c in columns]
    head = f"INSERT INTO {table.name} ({', '.join(names)}) VALUES "
    one = f"({', '.join('?' * len(names))})"
    driver = conn.connection.driver_connection
    per = max(1, min(ROWS_PER_STATEMENT, driver.getlimit(sqlite3.SQLITE_LIMIT_VARIABLE_NUMBER) // len(names)))  # type: ignore[union-attr]
    cursor = driver.cursor()  # type: ignore[union-attr]
    try:
        for start in range(0, len(rows), per):
            chunk = rows[start : start + per]
            cursor.execute(head + ", ".join([one] * len(chunk)), [value(r, n) for r in chunk for n in names])
        last = int(cursor.execute("SELECT last_insert_rowid()").fetchone()[0])
    finally:
        cursor.close()
    return list(range(last - len(rows) + 1, last + 1))


@dataclass
class _Item:
    rows: list[dict[str, Any]]
    future: "Future[list[int]]"
    idem: IdempotentRequest | None = None
    answer: Callable[[list[int]], Any] | None = None  # ids -> the response body stored with the key


class SampleWriter:
    def __init__(self, db: Database) -> None:
        self.db = db
        self._queue: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()
        self._insert = insert(SampleRow).returning(SampleRow.id, sort_by_parameter_order=True)

    def start(self) -> None:
        with self._lock:
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="execplain-sample-writer", daemon=True)
                self._thread.start()

    def submit(
        self, rows: Sequence[dict[str, Any]], idem: IdempotentRequest | None = None, answer: Callable[[list[int]], Any] | None = None
    ) -> "Future[list[int]]":
        """Queue rows of the samples table; the future gives their ids in order after the commit.
        With ``idem``, ``answer(ids)`` (status 200) is stored under its key in the same
        transaction, and the future fails with KeyTaken if the key was answered already."""
        fut: Future[list[int]] = Future()
        if not rows and idem is None:
            fut.set_result([])
            return fut
        self.start()
        self._queue.put(_Item(list(rows), fut, idem, answer))
        return fut

    def flush(self, timeout_s: float = 30.0) -> None:
        """Wait until every row queued before this call is committed (or failed)."""
        if self._thread is None:
            return
        fut: Future[list[int]] = Future()
        self._queue.put(_Item([], fut))
        fut.result(timeout_s)

    def stop(self) -> None:
        """Commit what is queued, then end the thread."""
        with self._lock:
            thread, self._thread = self._thread, None
        if thread is not None:
            self._queue.put(_STOP)
            thread.join(30)

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is _STOP:
                return
            batch = [item]
            size = len(item.rows)
            stop = False
            while size < MAX_BATCH_ROWS:
                try:
                    nxt = self._queue.get_nowait()
                except queue.Empty:
                    break
                if nxt is _STOP:
                    stop = True
                    break
                batch.append(nxt)
                size += len(nxt.rows)
            self._commit(batch)
            if stop:
                return

    def _insert_rows(self, conn: Connection, rows: list[dict[str, Any]]) -> list[int]:
        if self.db.is_sqlite:
            return insert_sqlite(conn, rows)
        return [int(i) for i in conn.execute(self._insert, rows).scalars()]

    def _commit(self, batch: list[_Item]) -> None:
        if not any(item.rows or item.idem for item in batch):  # only flush markers
            for item in batch:
                item.future.set_result([])
            return
        try:
            # Core on one connection, no ORM unit of work: this is the hot write path
            with self.db.gate(), self.db.engine.begin() as conn:
                taken = {}
                for i, item in enumerate(batch):
                    answer = find(conn, item.idem) if item.idem is not None else None
                    if answer is not None:
                        taken[i] = KeyTaken(item.idem, answer)  # type: ignore[arg-type]
                live = [item for i, item in enumerate(batch) if i not in taken]
                rows = [r for item in live for r in item.rows]
                ids = self._insert_rows(conn, rows) if rows else []
                split, start = [], 0
                for item in live:
                    split.append(ids[start : start + len(item.rows)])
                    start += len(item.rows)
                    if item.idem is not None:
                        save(conn, item.idem, 200, item.answer(split[-1]) if item.answer else {"ids": split[-1]})
        except IntegrityError:
            if len(batch) > 1:  # a key answered by another process meanwhile: settle each request alone
                for item in batch:
                    self._commit([item])
                return
            answer = lookup(self.db, batch[0].idem) if batch[0].idem is not None else None
            exc: Exception = KeyTaken(batch[0].idem, answer) if answer is not None else RuntimeError("storing samples failed")  # type: ignore[arg-type]
            batch[0].future.set_exception(exc)
            return
        except Exception as exc:
            log.exception("storing %d samples failed", sum(len(item.rows) for item in batch))
            for item in batch:
                item.future.set_exception(exc)
            return
        for i, item in enumerate(batch):
            if i in taken:
                item.future.set_exception(taken[i])
        for item, its_ids in zip(live, split):
            item.future.set_result(its_ids)
