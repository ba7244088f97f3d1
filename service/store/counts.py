"""Row counts for GET /health, recounted at most every ``ttl_s`` seconds: a COUNT(*) of two tables
on every call cost more than the rest of the request. Writes of this process invalidate them at
once; another worker's writes show within ``ttl_s``."""

from __future__ import annotations

import threading
import time

from . import crud
from .db import Database
from .tables import ExperienceRow, ModelRow

__all__ = ["RowCounts"]


class RowCounts:
    """(models, experiences) from the database, cached for ``ttl_s`` seconds."""

    def __init__(self, db: Database, ttl_s: float = 1.0) -> None:
        self.db = db
        self.ttl_s = ttl_s
        self._value: tuple[int, int] | None = None
        self._at = float("-inf")
        self._generation = 0  # bumped by invalidate: a count begun before a write must not be cached after it
        self._lock = threading.Lock()

    def fresh(self) -> tuple[int, int] | None:
        """The cached counts if younger than ``ttl_s`` (None when they must be recounted)."""
        value = self._value
        return value if value is not None and time.monotonic() - self._at < self.ttl_s else None

    def get(self) -> tuple[int, int]:
        """The counts, recounted if stale (blocking: a database read)."""
        value = self.fresh()
        if value is not None:
            return value
        with self._lock:
            value = self.fresh()
            if value is None:
                at, generation = time.monotonic(), self._generation
                with self.db.session() as session:
                    value = (crud.count_rows(session, ModelRow), crud.count_rows(session, ExperienceRow))
                if generation == self._generation:  # no write since the count began: cache it
                    self._value, self._at = value, at
        return value

    def invalidate(self) -> None:
        """Recount on the next call (after this process stored experiences or models), also when a
        count that began before the write is still running (it then answers but is not cached)."""
        self._generation += 1
        self._at = float("-inf")
