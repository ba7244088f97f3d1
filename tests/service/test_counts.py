"""/health's cached row counts (service/store/counts.py): a write of this process shows at once,
even when a count that began before the write is still running (it must not be cached after it)."""

from __future__ import annotations

import threading

from execplain.service.store import counts as counts_module
from execplain.service.store import crud
from execplain.service.store.counts import RowCounts
from execplain.service.store.db import Database
from execplain.service.store.tables import ExperienceRow
from tests.synthetic import grasp_experiences


def test_a_count_begun_before_a_write_is_not_cached_after_it(tmp_path, monkeypatch):
    db = Database(f"sqlite:///{tmp_path / 'c.db'}")
    db.create_all()
    counts = RowCounts(db, ttl_s=60.0)  # a long cache: only invalidation can refresh it
    assert counts.get() == (0, 0)
    counts.invalidate()
    started, release = threading.Event(), threading.Event()
    real = crud.count_rows

    def slow_count(session, table):  # the real count of experiences, held open until the write below is done
        n = real(session, table)
        if table is ExperienceRow:
            started.set()
            release.wait(10)
        return n

    monkeypatch.setattr(counts_module.crud, "count_rows", slow_count)
    seen: list[tuple[int, int]] = []
    reader = threading.Thread(target=lambda: seen.append(counts.get()))
    reader.start()
    assert started.wait(10)
    with db.write() as session:  # a write of this process, while the count is running
        crud.add_experiences(session, grasp_experiences(3, seed=1))
    counts.invalidate()
    release.set()
    reader.join(10)
    monkeypatch.setattr(counts_module.crud, "count_rows", real)
    assert seen == [(0, 0)]  # the running count answered what it saw
    assert counts.get() == (0, 3)  # and was not cached: the next call recounts


def test_counts_are_cached_for_their_ttl_without_writes(tmp_path):
    db = Database(f"sqlite:///{tmp_path / 'c.db'}")
    db.create_all()
    counts = RowCounts(db, ttl_s=60.0)
    assert counts.get() == (0, 0)
    with db.write() as session:  # another process's write, say: not invalidated here
        crud.add_experiences(session, grasp_experiences(2, seed=2))
    assert counts.get() == (0, 0)
    counts.invalidate()
    assert counts.get() == (0, 2)
