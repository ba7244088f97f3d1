"""The sample writer's SQLite fast path stores exactly what SQLAlchemy's insert stores, and the
write gate keeps writers of several processes one at a time without SQLite's sleeping busy wait."""

from __future__ import annotations

import json
import multiprocessing
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sqlalchemy import insert, select, text

from execplain.service.store import writer as writer_module
from execplain.service.store.db import Database, add_missing_columns
from execplain.service.store.tables import ModelRow, SampleRow
from execplain.service.store.writer import SampleWriter, insert_sqlite

FLOATS = st.floats(allow_nan=False, allow_infinity=False, width=64)
NAMES = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), min_size=1, max_size=8)
ROW = st.fixed_dictionaries(
    {
        "model_id": st.just(1),
        "candidate": st.integers(0, 10_000),
        "context": st.dictionaries(NAMES, st.lists(FLOATS, max_size=3), max_size=3),
        "parameters": st.dictionaries(NAMES, FLOATS, max_size=4),
        "accepted": st.booleans(),
        "verified": st.booleans(),
        "mode": NAMES,
        "success_mean": st.none() | FLOATS,
        "success_std": st.none() | FLOATS,
        "reasons": st.lists(st.text(max_size=30), max_size=3),
        "violated": st.lists(st.fixed_dictionaries({"relation": NAMES, "expected": st.booleans(), "actual": st.booleans()}), max_size=2),
        "explanation": st.none() | st.fixed_dictionaries({"accepted": st.booleans(), "summary": st.text(max_size=20)}),
        "seed": st.none() | st.integers(0, 2**63 - 1),
        "tau": st.none() | st.floats(0.0, 1.0),
    }
)
COLUMNS = [c.name for c in SampleRow.__table__.columns if c.name not in ("id", "created_at")]


@contextmanager
def _rows_per_statement(n: int) -> Iterator[None]:
    old, writer_module.ROWS_PER_STATEMENT = writer_module.ROWS_PER_STATEMENT, n
    try:
        yield
    finally:
        writer_module.ROWS_PER_STATEMENT = old


def _database(path: Path) -> Database:
    db = Database(f"sqlite:///{path}")
    db.create_all()
    with db.write() as session:
        if session.get(ModelRow, 1) is None:
            session.add(ModelRow(id=1, action="a", version=1, n_experiences=0, entropy_threshold=0.3, document={}, experience_ids=[]))
    return db


def _raw(db: Database, ids: list[int]) -> list[tuple]:
    """The stored text of each column (not parsed back: both paths must write the same bytes)."""
    cols = ", ".join(COLUMNS)
    with db.engine.connect() as conn:
        return [tuple(conn.exec_driver_sql(f"SELECT {cols} FROM samples WHERE id = ?", (i,)).one()) for i in ids]


@pytest.mark.slow  # 40 databases
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=st.lists(ROW, min_size=1, max_size=12), per=st.integers(1, 5))
def test_the_fast_insert_stores_what_sqlalchemy_stores(tmp_path_factory, rows, per):
    """Also across statement boundaries: ``per`` rows per multi-row INSERT."""
    db = _database(tmp_path_factory.mktemp("w") / "w.db")
    with db.engine.begin() as conn, _rows_per_statement(per):
        fast = insert_sqlite(conn, rows)
        slow = [int(i) for i in conn.execute(insert(SampleRow).returning(SampleRow.id, sort_by_parameter_order=True), rows).scalars()]
    assert fast == list(range(fast[0], fast[0] + len(rows))) and slow[0] == fast[-1] + 1
    assert _raw(db, fast) == _raw(db, slow)
    with db.session() as session:  # and read back through the ORM, each row is the row handed in
        for i, row in zip(fast, rows):
            got = session.get(SampleRow, i)
            assert {c: getattr(got, c) for c in COLUMNS} == row
            assert got.created_at.tzinfo is not None
    db.dispose()


def test_the_writer_answers_each_request_its_own_ids(tmp_path):
    db = _database(tmp_path / "w.db")
    writer = SampleWriter(db)
    batches = [[{c: v for c, v in _row(i, j).items()} for j in range(k)] for i, k in enumerate([1, 16, 3, 7, 1])]
    futures = [writer.submit(b) for b in batches]
    answers = [f.result(10) for f in futures]
    writer.stop()
    with db.session() as session:
        for batch, ids in zip(batches, answers):
            assert len(ids) == len(batch)
            assert [session.get(SampleRow, i).candidate for i in ids] == [r["candidate"] for r in batch]
            assert {session.get(SampleRow, i).seed for i in ids} == {batch[0]["seed"]}
    db.dispose()


def _row(request: int, candidate: int) -> dict:
    return {
        "model_id": 1,
        "candidate": candidate,
        "context": {"x": [request]},
        "parameters": {"dx": candidate / 10},
        "accepted": candidate == 0,
        "verified": True,
        "mode": "default",
        "success_mean": None,
        "success_std": None,
        "reasons": [],
        "violated": [],
        "explanation": None,
        "seed": request,
        "tau": None,
    }


def _hold_the_gate(path: str, log: str, rounds: int) -> None:
    db = Database(f"sqlite:///{path}")
    for _ in range(rounds):
        with db.write() as session:
            with open(log, "a") as f:
                f.write("in\n")
            session.execute(text("UPDATE models SET n_experiences = n_experiences + 1 WHERE id = 1"))
            time.sleep(0.002)
            with open(log, "a") as f:
                f.write("out\n")
    db.dispose()


@pytest.mark.slow  # several writer processes
def test_writers_of_several_processes_take_turns(tmp_path):
    path, log = tmp_path / "g.db", tmp_path / "gate.log"
    _database(path).dispose()
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_hold_the_gate, args=(str(path), str(log), 25)) for _ in range(3)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    lines = log.read_text().split()
    assert lines == ["in", "out"] * 75  # never two writers inside at once
    db = Database(f"sqlite:///{path}")
    with db.session() as session:
        assert session.execute(select(ModelRow.n_experiences).where(ModelRow.id == 1)).scalar_one() == 75
    db.dispose()
    assert Path(f"{path}-writelock").exists()


def test_an_older_database_gains_the_new_nullable_columns(tmp_path):
    """``create_all`` adds columns a newer version declares (here samples.tau) to an existing
    table; the older rows read as null and keep their data."""

    db = _database(tmp_path / "old.db")
    with db.engine.begin() as conn:
        conn.exec_driver_sql("ALTER TABLE samples DROP COLUMN tau")  # the table as version 0.1 made it
        cols = ", ".join(c for c in COLUMNS if c != "tau")
        row = {k: v for k, v in _row(1, 0).items() if k != "tau"}
        conn.exec_driver_sql(
            f"INSERT INTO samples ({cols}, created_at) VALUES ({', '.join('?' * len(row))}, '2026-01-01 00:00:00.000000')",
            tuple(json.dumps(v) if isinstance(v, (dict, list)) else v for v in (row[c] for c in COLUMNS if c != "tau")),
        )
    db.create_all()
    assert add_missing_columns(db.engine) == []  # added once, by create_all
    with db.session() as session:
        old = session.get(SampleRow, 1)
        assert old.tau is None and old.parameters == {"dx": 0.0} and old.seed == 1
    writer = SampleWriter(db)
    [new_id] = writer.submit([dict(_row(2, 0), tau=0.8)]).result(10)
    writer.stop()
    with db.session() as session:
        assert session.get(SampleRow, new_id).tau == 0.8
    db.dispose()
