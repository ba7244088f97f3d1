"""Jobs are bounded (queued + running, 429 with Retry-After when full) and can be cancelled with
DELETE /v1/jobs/{id}: a queued job never starts, a running one's process is stopped."""

from __future__ import annotations

import time
from typing import Any

import pytest

from execplain.service.store import crud

from .conftest import make_client, make_settings

pytestmark = pytest.mark.slow  # experiment jobs in their own processes: the full lane runs these (docs/contributing.md)

LONG = {"scenario": "pull_cup", "n_train": 500, "n_eval": 500, "seed": 1, "world": "floating"}  # minutes of episodes: never done in a test


def _wait(c: Any, job_id: str, *status: str, timeout: float = 60) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while True:
        job = c.get(f"/v1/jobs/{job_id}").json()
        if job["status"] in status or time.monotonic() > deadline:
            return job
        time.sleep(0.1)


def _gone(c: Any, job_id: str, timeout: float = 10) -> bool:
    """Whether this server process has let go of the job (its thread, and so its process, ended)."""
    jobs = c.app.state.services.jobs
    deadline = time.monotonic() + timeout
    while job_id in jobs._jobs:
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def test_a_full_job_queue_answers_429_with_retry_after_until_a_job_is_cancelled(tmp_path):
    with make_client(make_settings(tmp_path, max_open_jobs=2)) as c:
        first = c.post("/v1/sim/experiments", json=LONG).json()["job_id"]
        second = c.post("/v1/sim/experiments", json=LONG).json()["job_id"]
        t = time.perf_counter()
        r = c.post("/v1/sim/experiments", json=LONG)
        assert time.perf_counter() - t < 2  # refused without starting anything
        assert r.status_code == 429 and r.headers["Retry-After"] == "30"
        detail = r.json()["detail"]
        assert detail["code"] == "too_many" and "EXECPLAIN_MAX_OPEN_JOBS" in detail["message"] and "2" in detail["message"]
        assert c.delete(f"/v1/jobs/{second}").json()["status"] == "cancelled"
        third = c.post("/v1/sim/experiments", json=LONG)
        assert third.status_code == 202
        for job_id in (first, third.json()["job_id"]):
            assert c.delete(f"/v1/jobs/{job_id}").status_code == 200


def test_cancelling_a_running_job_stops_its_process(tmp_path):
    with make_client(make_settings(tmp_path)) as c:
        job_id = c.post("/v1/sim/experiments", json=LONG).json()["job_id"]
        assert _wait(c, job_id, "running")["status"] == "running"
        r = c.delete(f"/v1/jobs/{job_id}")
        assert r.status_code == 200
        job = r.json()
        assert job["status"] == "cancelled" and "cancelled" in job["error"] and job["result"] is None
        assert _gone(c, job_id)
        time.sleep(0.5)
        assert c.get(f"/v1/jobs/{job_id}").json()["status"] == "cancelled"  # nothing overwrote it


def test_a_queued_job_cancelled_never_starts(tmp_path):
    with make_client(make_settings(tmp_path, sim_workers=1)) as c:
        running = c.post("/v1/sim/experiments", json=LONG).json()["job_id"]
        queued = c.post("/v1/sim/experiments", json=LONG).json()["job_id"]
        assert _wait(c, running, "running")["status"] == "running"
        assert c.get(f"/v1/jobs/{queued}").json()["status"] == "queued"  # one experiment at a time here
        assert c.delete(f"/v1/jobs/{queued}").json()["status"] == "cancelled"
        assert _gone(c, queued, timeout=2)
        assert c.delete(f"/v1/jobs/{running}").status_code == 200
        assert _gone(c, running)


def test_a_job_cancelled_by_another_server_process_stops_here(tmp_path):
    with make_client(make_settings(tmp_path)) as c:
        job_id = c.post("/v1/sim/experiments", json=LONG).json()["job_id"]
        assert _wait(c, job_id, "running")["status"] == "running"
        with c.app.state.services.db.write() as session:  # as a DELETE answered by another worker writes it
            assert crud.cancel_job(session, job_id) is True
        assert _gone(c, job_id, timeout=5)
        assert c.get(f"/v1/jobs/{job_id}").json()["status"] == "cancelled"


def test_cancel_needs_the_key_and_a_job_that_is_still_open(tmp_path):
    with make_client(make_settings(tmp_path, api_key="k3y")) as c:
        key = {"X-API-Key": "k3y"}
        job_id = c.post(
            "/v1/sim/experiments", json={"scenario": "pull_cup", "n_train": 4, "n_eval": 1, "seed": 2, "world": "floating"}, headers=key
        ).json()["job_id"]
        assert c.delete(f"/v1/jobs/{job_id}").status_code == 401
        assert c.delete("/v1/jobs/nope", headers=key).status_code == 404
        done = _wait(c, job_id, "succeeded", "failed", timeout=120)["status"]  # (4 episodes may learn no model: failed)
        assert done in ("succeeded", "failed")
        r = c.delete(f"/v1/jobs/{job_id}", headers=key)
        assert r.status_code == 409 and r.json()["detail"]["field"] == "job_id" and done in r.json()["detail"]["message"]
