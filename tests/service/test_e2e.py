"""End to end: the real ``execplain serve`` on a free loopback port with a temporary SQLite file,
through a restart."""

from __future__ import annotations

import os
import subprocess
import sys

import httpx
import pytest

from tests.serving import ROOT, free_port, running_server

from .conftest import BAD_GRASP, DRAWER_CONTEXT


@pytest.mark.slow
def test_serve_learn_sample_why_diagnose_simulate_and_restart(tmp_path, drawer_records):
    db, port, log = tmp_path / "e2e.db", free_port(), tmp_path / "server.log"
    with running_server(db, log, port) as url, httpx.Client(base_url=url, timeout=60) as c:
        assert c.get("/health").json()["models"] == 3  # seeded on first start
        ids = c.post("/v1/experiences", json={"experiences": drawer_records}).json()["ids"]
        assert len(ids) == len(drawer_records)
        model = c.post("/v1/models", json={"action": "grasp_handle", "object": "drawer_handle"}).json()
        assert model["version"] == 2
        mid = model["id"]
        for seed in range(50):  # the first seed whose draw has candidates rejected by R and by F
            sampled = c.post(
                f"/v1/models/{mid}/sample", json={"context": DRAWER_CONTEXT, "count": 5, "seed": seed, "include_rejected": True}
            ).json()
            by_r = [r for r in sampled["rejected"] if r["violated"]]
            by_f = [r for r in sampled["rejected"] if not r["violated"] and r["reasons"][0].startswith(("F below tau", "outranked"))]
            if by_r and by_f:
                break
        else:
            pytest.fail("no seed in 0-49 drew candidates rejected by R and by F")
        assert sampled["summary"]["method"] == "guided"
        rejected = by_r[0]  # rejected by a literal
        why = c.get(f"/v1/samples/{rejected['id']}/why").json()
        assert why["status"] == "rejected" and why["explanation"]["violated"]
        why_f = c.get(f"/v1/samples/{by_f[0]['id']}/why").json()  # rejected by F: the reasons say so, and R accepts
        assert why_f["status"] == "rejected" and "F = " in why_f["reasons"][0] and why_f["explanation"]["accepted"]
        diagnosis = c.post(
            f"/v1/models/{mid}/diagnose",
            json={"context": DRAWER_CONTEXT, "parameters": BAD_GRASP, "outcome": {"success": False, "severity": "severe"}},
        ).json()
        assert diagnosis["method"] == "violation" and diagnosis["diagnoses"]
        episode = c.post(
            "/v1/sim/execute", json={"scenario": "drawer_handle", "model_id": mid, "seed": 2, "record": True, "world": "floating"}
        ).json()
        assert episode["experience_id"] and episode["severity"] in ("none", "failure", "severe")
        total = c.get("/v1/experiences", params={"limit": 1}).json()["total"]
    # kill and restart on the same database
    with running_server(db, log) as url, httpx.Client(base_url=url, timeout=60) as c:
        assert c.get("/v1/experiences", params={"limit": 1}).json()["total"] == total
        assert c.get(f"/v1/models/{mid}").json()["experience_ids"] == model["experience_ids"]
        assert c.get(f"/v1/samples/{rejected['id']}/why").json() == why
        assert c.get(f"/v1/samples/{sampled['samples'][0]['id']}").json()["accepted"] is True
        stored = c.get("/v1/experiences", params={"limit": 1, "offset": episode["experience_id"] - 1}).json()["experiences"][0]
        assert stored["parameters"] == episode["experience"]["parameters"]
    assert "Traceback" not in log.read_text()


@pytest.mark.slow  # a server process
def test_serve_with_an_unusable_database_exits_2_naming_the_setting(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "execplain.service.cli",
            "serve",
            "--port",
            str(free_port()),
            "--database-url",
            f"sqlite:///{tmp_path / 'missing' / 'x.db'}",
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2
    assert "EXECPLAIN_DATABASE_URL" in out.stderr and "Traceback" not in out.stderr
