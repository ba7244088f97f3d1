"""One learn at a time per action and object, across every server process on the database.

A learn takes a ticket (a row: the key, the process holding it) and runs when its ticket is the
oldest of its key; at most ``max_waiting`` tickets wait behind the running one, a further learn
is refused at once. Rows rather than a lock in the process: ``execplain serve --workers N`` runs
N processes over one database (and several servers may share a PostgreSQL one). A ticket whose
process is gone (same host) is dropped by the next learner that looks; one of another host is
dropped after ``STALE_S``.
"""

from __future__ import annotations

import contextlib
import os
import socket
import threading
import time
from collections.abc import Iterator
from datetime import datetime, timedelta

from sqlalchemy import Integer, String, delete, func, select
from sqlalchemy.orm import Mapped, Session, mapped_column

from .db import Database
from .liveness import process_started
from .tables import Base, UTCDateTime, utcnow

__all__ = ["LearnTicketRow", "LearnQueue", "LearnQueueFull"]

STALE_S = 3600.0  # a ticket of another host older than this is taken for abandoned
_POLL_S = 0.05  # how often a waiting learn looks whether its turn came (a release in this process wakes it at once)
_SWEEP_S = 1.0  # how often a waiting learn drops the tickets of processes that are gone


class LearnTicketRow(Base):
    """A learn of (action, object_key) running (the oldest id of its key) or waiting."""

    __tablename__ = "learn_tickets"
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    action: Mapped[str] = mapped_column(String(128), index=True)
    object_key: Mapped[str] = mapped_column(String(256))
    host: Mapped[str] = mapped_column(String(255))
    pid: Mapped[int] = mapped_column(Integer)
    started: Mapped[str] = mapped_column(String(64))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)


class LearnQueueFull(Exception):
    """``waiting`` learns of the key wait already (besides the running one)."""

    def __init__(self, waiting: int) -> None:
        super().__init__(waiting)
        self.waiting = waiting


class LearnQueue:
    """Tickets per (action, object) in the database; ``turn`` is the context manager."""

    def __init__(self, db: Database, max_waiting: int) -> None:
        self.db, self.max_waiting = db, max_waiting
        self._released = threading.Condition()
        self._me: tuple[str, int, str] | None = None

    def _identity(self) -> tuple[str, int, str]:
        if self._me is None or self._me[1] != os.getpid():
            self._me = (socket.gethostname(), os.getpid(), process_started(os.getpid()) or "")
        return self._me

    def _sweep(self, session: Session, action: str, key: str) -> None:
        """Drop the key's tickets whose process is gone (this host) or that are stale (others)."""

        host = socket.gethostname()
        old = utcnow() - timedelta(seconds=STALE_S)
        rows = session.execute(
            select(LearnTicketRow.id, LearnTicketRow.host, LearnTicketRow.pid, LearnTicketRow.started, LearnTicketRow.created_at).where(
                LearnTicketRow.action == action, LearnTicketRow.object_key == key
            )
        ).all()
        gone = [
            tid
            for tid, h, pid, started, created in rows
            if (h == host and process_started(int(pid)) not in (started, "alive")) or (h != host and created < old)
        ]
        if gone:
            session.execute(delete(LearnTicketRow).where(LearnTicketRow.id.in_(gone)))

    def _take(self, action: str, key: str, wait: bool) -> int | None:
        host, pid, started = self._identity()
        with self.db.write() as session:
            self._sweep(session, action, key)
            held = int(
                session.scalar(
                    select(func.count(LearnTicketRow.id)).where(LearnTicketRow.action == action, LearnTicketRow.object_key == key)
                )
                or 0
            )
            if held and not wait:
                return None
            if held > self.max_waiting:
                raise LearnQueueFull(held - 1)
            row = LearnTicketRow(action=action, object_key=key, host=host, pid=pid, started=started)
            session.add(row)
            session.flush()
            return int(row.id)

    def _first(self, action: str, key: str) -> int | None:
        with self.db.session() as session:
            return session.scalar(
                select(func.min(LearnTicketRow.id)).where(LearnTicketRow.action == action, LearnTicketRow.object_key == key)
            )

    @contextlib.contextmanager
    def turn(self, action: str, object_name: str | None, wait: bool = True) -> Iterator[bool]:
        """Wait for this learn's turn on (action, object) and hold it in the block (yields True);
        with ``wait`` false, yields False at once when another learn holds or awaits the key.
        LearnQueueFull when ``max_waiting`` learns wait already."""
        key = object_name or ""
        ticket = self._take(action, key, wait)
        if ticket is None:
            yield False
            return
        try:
            swept = time.monotonic()
            while self._first(action, key) != ticket:
                with self._released:
                    self._released.wait(_POLL_S)
                if time.monotonic() - swept > _SWEEP_S:
                    swept = time.monotonic()
                    with self.db.write() as session:
                        self._sweep(session, action, key)
            yield True
        finally:
            with self.db.write() as session:
                session.execute(delete(LearnTicketRow).where(LearnTicketRow.id == ticket))
            with self._released:
                self._released.notify_all()
