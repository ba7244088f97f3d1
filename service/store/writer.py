"""Group commit of samples: one writer thread inserts what concurrent requests queued, in one
transaction, and hands each request its ids once committed (so responses only name durable rows).

Requests wait on a future (``asyncio.wrap_future`` in async endpoints), never on the write lock,
so the event loop is not blocked while another thread writes.
"""
from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Sequence
from concurrent.futures import Future
from typing import Any

from sqlalchemy import insert

from .db import Database
from .tables import SampleRow

__all__ = ["SampleWriter"]

log = logging.getLogger("execplain.store")
_STOP = object()
MAX_BATCH_ROWS = 5000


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

    def submit(self, rows: Sequence[dict[str, Any]]) -> "Future[list[int]]":
        """Queue rows of the samples table; the future gives their ids in order after the commit."""
        fut: Future[list[int]] = Future()
        if not rows:
            fut.set_result([])
            return fut
        self.start()
        self._queue.put((list(rows), fut))
        return fut

    def flush(self, timeout_s: float = 30.0) -> None:
        """Wait until every row queued before this call is committed (or failed)."""
        if self._thread is None:
            return
        fut: Future[list[int]] = Future()
        self._queue.put(([], fut))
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
            size = len(item[0])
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
                size += len(nxt[0])
            self._commit(batch)
            if stop:
                return

    def _commit(self, batch: list[tuple[list[dict[str, Any]], "Future[list[int]]"]]) -> None:
        rows = [r for rs, _ in batch for r in rs]
        if not rows:  # only flush markers
            for _, fut in batch:
                fut.set_result([])
            return
        try:
            # Core on one connection, no ORM unit of work: this is the hot write path
            with self.db.gate(), self.db.engine.begin() as conn:
                result = conn.execute(self._insert, rows)
                ids = [int(i) for i in result.scalars()]
        except Exception as exc:
            log.exception("storing %d samples failed", len(rows))
            for _, fut in batch:
                fut.set_exception(exc)
            return
        start = 0
        for rs, fut in batch:
            fut.set_result(ids[start:start + len(rs)])
            start += len(rs)
