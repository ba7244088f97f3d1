"""POST /v1/sim/experiments with ``acquisition`` on the real ``execplain serve``."""

from __future__ import annotations

import time

import httpx
import pytest

from tests.serving import running_server


def _wait(c: httpx.Client, job_id: str, seconds: float = 120) -> dict:
    deadline = time.monotonic() + seconds
    while True:
        job = c.get(f"/v1/jobs/{job_id}").json()
        if job["status"] in ("succeeded", "failed") or time.monotonic() > deadline:
            return job
        time.sleep(0.1)


@pytest.mark.slow
def test_an_active_experiment_job_and_a_bad_acquisition(tmp_path):
    with (
        running_server(tmp_path / "acq.db", tmp_path / "server.log", EXECPLAIN_SEED_ON_START="false") as url,
        httpx.Client(base_url=url, timeout=60) as c,
    ):
        bad = c.post("/v1/sim/experiments", json={"scenario": "pull_cup", "n_train": 8, "acquisition": "clever"})
        assert bad.status_code == 422 and bad.json()["detail"]["field"] == "acquisition", bad.text
        assert "random" in bad.json()["detail"]["message"] and "active" in bad.json()["detail"]["message"]
        r = c.post(
            "/v1/sim/experiments",
            json={"scenario": "pull_cup", "n_train": 8, "n_eval": 2, "seed": 3, "acquisition": "active", "world": "floating"},
        )
        assert r.status_code == 202, r.text
        job = _wait(c, r.json()["job_id"])
        assert job["status"] == "succeeded", job
        assert job["request"]["acquisition"] == "active"
        summary = job["result"]["summary"]
        assert summary["acquisition"] == "active" and summary["train"]["trials"] == 8
        default = c.post(
            "/v1/sim/experiments", json={"scenario": "pull_cup", "n_train": 8, "n_eval": 1, "seed": 3, "world": "floating"}
        ).json()
        job = _wait(c, default["job_id"])
        assert job["status"] == "succeeded" and job["result"]["summary"]["acquisition"] == "random"
