"""Retry-safe writes through a crash: the real ``execplain serve`` (two uvicorn workers on one
SQLite file) is killed with SIGKILL while several threads post experience batches and samples with
Idempotency-Keys; after a restart every unanswered request is retried with its key. Nothing
acknowledged is lost and nothing is stored twice."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
import zlib
from pathlib import Path

import httpx
import pytest

from tests.serving import ROOT, free_port
from tests.synthetic import grasp_experiences

from .conftest import DRAWER_CONTEXT

BATCH = 50
WRITERS = 4
ACKED_BEFORE_KILL = 3  # every writer has this many answers before the kill: the writes are under way


def start_server(db: Path, port: int, log: Path) -> subprocess.Popen[bytes]:
    """``execplain serve --workers 2`` in its own process group (SIGKILL reaches every worker)."""
    env = dict(os.environ, EXECPLAIN_DATABASE_URL=f"sqlite:///{db}", EXECPLAIN_LOG_LEVEL="warning", PYTHONPATH=str(ROOT))
    env.pop("EXECPLAIN_API_KEY", None)
    with open(log, "a") as out:
        proc = subprocess.Popen(
            [sys.executable, "-m", "execplain.service.cli", "serve", "--port", str(port), "--workers", "2"],
            cwd=db.parent,
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"http://127.0.0.1:{port}/health", timeout=1).status_code == 200:
                return proc
        except httpx.TransportError:
            time.sleep(0.1)
        if proc.poll() is not None:
            break
    os.killpg(proc.pid, signal.SIGKILL)
    raise RuntimeError(f"server did not start:\n{log.read_text()}")


def batch(key: str) -> dict:
    records = grasp_experiences(BATCH, seed=zlib.crc32(key.encode()))  # the same body in every process and run
    for i, r in enumerate(records):
        r["robot_id"], r["seed"] = key, i  # each stored record names its request and place
    return {"experiences": records}


def sample_body(key: str) -> dict:
    return {"context": DRAWER_CONTEXT, "count": 2, "include_rejected": True}  # unseeded: a second draw would differ


class Writer(threading.Thread):
    """Posts keyed requests until the server stops answering; remembers what was acknowledged,
    the one request left without an answer, and any answer that was not a success (checked by
    the test's own thread: an assertion here could not fail the test)."""

    def __init__(self, url: str, name: str, path: str, make) -> None:
        super().__init__(daemon=True)
        self.url, self.prefix, self.path, self.make = url, name, path, make
        self.acked: dict[str, dict] = {}
        self.unanswered: list[str] = []
        self.failures: list[str] = []
        self.under_way = threading.Event()  # set after ACKED_BEFORE_KILL answers

    def run(self) -> None:
        try:
            with httpx.Client(base_url=self.url, timeout=10) as c:
                for n in range(10_000):
                    key = f"{self.prefix}-{n}"
                    try:
                        r = c.post(self.path, json=self.make(key), headers={"Idempotency-Key": key})
                    except httpx.TransportError:
                        self.unanswered.append(key)
                        return
                    if r.status_code not in (200, 201):
                        self.failures.append(f"{key}: {r.status_code} {r.text[:300]}")
                        return
                    self.acked[key] = r.json()
                    if len(self.acked) >= ACKED_BEFORE_KILL:
                        self.under_way.set()
        finally:
            self.under_way.set()  # never leave the test waiting on a writer that stopped


@pytest.mark.slow
def test_sigkill_mid_write_then_retries_lose_nothing_and_store_nothing_twice(tmp_path):
    db, log = tmp_path / "crash.db", tmp_path / "server.log"
    port = free_port()
    proc = start_server(db, port, log)
    url = f"http://127.0.0.1:{port}"
    writers = [Writer(url, f"exp{i}", "/v1/experiences", batch) for i in range(WRITERS)]
    writers.append(Writer(url, "smp", "/v1/models/1/sample", sample_body))
    for w in writers:
        w.start()
    for w in writers:  # kill once every writer has been answered a few times, not after a guessed delay
        assert w.under_way.wait(60), f"{w.prefix} got no answers: {w.failures}"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    for w in writers:
        w.join(30)
        assert not w.is_alive(), f"{w.prefix} still posting after the kill"
    assert not [f for w in writers for f in w.failures]
    acked = {k: v for w in writers for k, v in w.acked.items()}
    unanswered = [(w, k) for w in writers for k in w.unanswered]
    assert all(len(w.acked) >= ACKED_BEFORE_KILL for w in writers)  # the writes were under way when it died
    assert all(len(w.unanswered) == 1 for w in writers)  # each writer lost exactly the answer in flight

    port = free_port()
    proc = start_server(db, port, log)
    url = f"http://127.0.0.1:{port}"
    try:
        with httpx.Client(base_url=url, timeout=30) as c:
            for w, key in unanswered:  # the robot retries what it never heard back about
                r = c.post(w.path, json=w.make(key), headers={"Idempotency-Key": key})
                assert r.status_code in (200, 201), r.text
                acked[key] = r.json()
            for key in list(acked)[:: max(1, len(acked) // 10)]:  # and a retry of an answered one replays it
                w = next(w for w in writers if key.startswith(w.prefix + "-"))
                r = c.post(w.path, json=w.make(key), headers={"Idempotency-Key": key})
                assert r.headers.get("idempotent-replayed") == "true" and r.json() == acked[key]
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)

    with sqlite3.connect(db) as conn:
        stored: dict[str, list[int]] = {}
        for eid, key, _seed in conn.execute(
            "SELECT id, json_extract(record, '$.robot_id'), json_extract(record, '$.seed') "
            "FROM experiences WHERE json_extract(record, '$.robot_id') IS NOT NULL ORDER BY id"
        ):
            stored.setdefault(key, []).append(eid)
        sample_rows = conn.execute("SELECT id FROM samples ORDER BY id").fetchall()
    exp_keys = {k for k in acked if k.startswith("exp")}
    assert set(stored) == exp_keys  # every acknowledged or retried batch is there, no other
    for key in exp_keys:
        assert stored[key] == acked[key]["ids"]  # once: exactly the answered ids, BATCH of them
        assert len(stored[key]) == BATCH
    answered_samples = sorted(s["id"] for k, a in acked.items() if k.startswith("smp") for s in a["samples"] + a["rejected"])
    assert len(answered_samples) == len(set(answered_samples))
    # rows of answered sample requests all exist; rows beyond them could only be a lost answer stored twice
    assert {i for (i,) in sample_rows} == set(answered_samples)
    assert "Traceback" not in log.read_text()
