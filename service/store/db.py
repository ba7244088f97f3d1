"""The engine and sessions: SQLite (WAL, busy timeout, one in-process write gate) or PostgreSQL."""
from __future__ import annotations

import contextlib
import json
import threading
from collections.abc import Iterator
from typing import Any

import orjson
from sqlalchemy import create_engine, event
from sqlalchemy.engine import Engine
from sqlalchemy.orm import Session, sessionmaker
from sqlalchemy.pool import StaticPool

from .tables import Base

__all__ = ["Database"]


class Database:
    """One engine with a session factory; ``write()`` is a committed transaction.

    SQLite allows one writer at a time and its busy handler sleeps in milliseconds, so writers
    of this process queue on a lock instead (the busy timeout still covers other processes).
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
        self._gate: contextlib.AbstractContextManager[Any] = threading.Lock() if self.is_sqlite else contextlib.nullcontext()

    def create_all(self) -> None:
        """Create missing tables; tolerates another worker process creating them at the same time."""
        from sqlalchemy.exc import OperationalError, ProgrammingError

        for attempt in range(3):
            try:
                Base.metadata.create_all(self.engine)
                return
            except (OperationalError, ProgrammingError):
                if attempt == 2:
                    raise

    def session(self) -> Session:
        return self.sessions()

    def gate(self) -> contextlib.AbstractContextManager[Any]:
        """The in-process write lock (a no-op for PostgreSQL)."""
        return self._gate

    @contextlib.contextmanager
    def write(self) -> Iterator[Session]:
        """A session whose work is committed on exit (rolled back on error), writers serialised."""
        with self._gate, self.sessions() as session, session.begin():
            yield session

    def dispose(self) -> None:
        self.engine.dispose()


def json_dumps(value: Any) -> str:
    """JSON columns by orjson (the sample writer's hot path encodes five per row); the standard
    library for what orjson refuses (integers beyond 64 bits)."""
    try:
        return orjson.dumps(value, option=orjson.OPT_NON_STR_KEYS | orjson.OPT_SERIALIZE_NUMPY).decode()
    except TypeError:
        return json.dumps(value)


def _sqlite_pragmas(dbapi_connection: Any, _record: Any) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.execute("PRAGMA busy_timeout=30000")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.close()
