"""The engine and sessions: SQLite (WAL, busy timeout, one write gate across threads and worker
processes) or PostgreSQL."""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import threading
from collections.abc import Iterator
from typing import Any

import orjson
from sqlalchemy import create_engine, event, inspect
from sqlalchemy.engine import Engine
from sqlalchemy.exc import OperationalError, ProgrammingError
from sqlalchemy.orm import Session, sessionmaker
from sqlalchemy.pool import StaticPool

from .tables import Base

__all__ = ["Database"]


class Database:
    """One engine with a session factory; ``write()`` is a committed transaction.

    SQLite allows one writer at a time and its busy handler sleeps in growing steps (1 ms up to
    100 ms), so a writer that keeps losing the race waits for seconds. Writers therefore queue
    on a gate instead: a thread lock in the process and, for a database file, an exclusive
    ``flock`` on ``<file>-writelock`` shared by every worker process (the kernel wakes the next
    waiter as soon as the lock is released). The busy timeout still covers other programs.
    """

    def __init__(self, url: str) -> None:
        self.url = url
        self.is_sqlite = url.startswith("sqlite")
        kwargs: dict[str, Any] = {}
        if self.is_sqlite:
            kwargs["connect_args"] = {"check_same_thread": False, "timeout": 30}
            if url in ("sqlite://", "sqlite:///:memory:"):
                kwargs["poolclass"] = StaticPool
        else:
            kwargs["pool_pre_ping"] = True
        self.engine: Engine = create_engine(url, json_serializer=json_dumps, json_deserializer=orjson.loads, **kwargs)
        if self.is_sqlite:
            event.listen(self.engine, "connect", _sqlite_pragmas)
        self.sessions = sessionmaker(self.engine, expire_on_commit=False)
        self._gate: contextlib.AbstractContextManager[Any] = contextlib.nullcontext()
        if self.is_sqlite:
            path = self.engine.url.database
            self._gate = WriteGate(None if not path or path == ":memory:" or path.startswith("file:") else path + "-writelock")

    def create_all(self) -> None:
        """Create missing tables; tolerates another worker process creating them at the same time."""

        for attempt in range(3):
            try:
                Base.metadata.create_all(self.engine)
                add_missing_columns(self.engine)
                return
            except (OperationalError, ProgrammingError):
                if attempt == 2:
                    raise

    def session(self) -> Session:
        return self.sessions()

    def gate(self) -> contextlib.AbstractContextManager[Any]:
        """The write gate (a no-op for PostgreSQL, whose writers do not wait on one lock)."""
        return self._gate

    @contextlib.contextmanager
    def write(self) -> Iterator[Session]:
        """A session whose work is committed on exit (rolled back on error), writers serialised."""
        with self._gate, self.sessions() as session, session.begin():
            yield session

    def dispose(self) -> None:
        self.engine.dispose()


class WriteGate:
    """One writer at a time: a thread lock, then (for a file) an exclusive flock on ``lock_path``.

    The file is opened once per process (a forked worker opens its own: flock belongs to an open
    file description, so sharing the parent's would let both in)."""

    def __init__(self, lock_path: str | None) -> None:
        self.lock_path = lock_path
        self._lock = threading.Lock()
        self._fd: int | None = None
        self._pid = 0

    def _file(self) -> int | None:
        if self.lock_path is None:
            return None
        if self._fd is None or self._pid != os.getpid():
            self._fd, self._pid = os.open(self.lock_path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644), os.getpid()
        return self._fd

    def __enter__(self) -> "WriteGate":
        self._lock.acquire()
        try:
            fd = self._file()
            if fd is not None:
                fcntl.flock(fd, fcntl.LOCK_EX)
        except BaseException:
            self._lock.release()
            raise
        return self

    def __exit__(self, *exc: Any) -> None:
        try:
            if self._fd is not None and self._pid == os.getpid():
                fcntl.flock(self._fd, fcntl.LOCK_UN)
        finally:
            self._lock.release()


def json_dumps(value: Any) -> str:
    """JSON columns by orjson (the sample writer's hot path encodes five per row); the standard
    library for what orjson refuses (integers beyond 64 bits)."""
    try:
        return orjson.dumps(value, option=orjson.OPT_NON_STR_KEYS | orjson.OPT_SERIALIZE_NUMPY).decode()
    except TypeError:
        return json.dumps(value)


def add_missing_columns(engine: Engine) -> list[str]:
    """Add the nullable columns a newer version declares to the tables of an older database
    (``create_all`` creates missing tables only); returns "table.column" for each one added.
    Only nullable columns without a default qualify, so old rows read as null, which the code
    handles; anything else would need a real migration and is left alone."""
    inspector = inspect(engine)
    names = inspector.get_table_names()
    added = []
    for table in Base.metadata.sorted_tables:
        if table.name not in names:
            continue
        present = {c["name"] for c in inspector.get_columns(table.name)}
        for column in table.columns:
            if column.name in present or not column.nullable or column.default is not None or column.server_default is not None:
                continue
            kind = column.type.compile(dialect=engine.dialect)
            with engine.begin() as conn:
                conn.exec_driver_sql(f"ALTER TABLE {table.name} ADD COLUMN {column.name} {kind}")
            added.append(f"{table.name}.{column.name}")
    return added


def _sqlite_pragmas(dbapi_connection: Any, _record: Any) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.execute("PRAGMA busy_timeout=30000")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.close()
