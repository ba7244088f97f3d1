"""The service on a real PostgreSQL server (by URL): the main flow, version numbering under
concurrent learners, and persistence across an app restart."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from tests.service.conftest import BAD_GRASP, DRAWER_CONTEXT, make_client, make_settings
from tests.service.postgres import available, postgres_server

pytestmark = [
    pytest.mark.skipif(available() is not None, reason=str(available())),
    pytest.mark.slow,
]  # a PostgreSQL server starts: the full lane runs it


@pytest.fixture(scope="module")
def pg_url():
    with postgres_server() as url:
        yield url


def test_flow_and_restart_on_postgres(pg_url, tmp_path: Path, drawer_records):
    settings = make_settings(tmp_path, database_url=pg_url)
    with make_client(settings) as c:
        health = c.get("/health").json()
        assert health["status"] == "ok" and health["database"] == "postgresql" and health["models"] == 3
        ids = c.post("/v1/experiences", json={"experiences": drawer_records}).json()["ids"]
        assert len(ids) == len(drawer_records)
        bad = [dict(drawer_records[0]), {**drawer_records[1], "parameters": {"dx": 0}}]
        assert c.post("/v1/experiences", json={"experiences": bad}).status_code == 422  # atomic: nothing stored
        with ThreadPoolExecutor(4) as pool:  # concurrent learners get distinct versions
            models = list(
                pool.map(lambda _: c.post("/v1/models", json={"action": "grasp_handle", "object": "drawer_handle"}).json(), range(4))
            )
        versions = sorted(m["version"] for m in models)
        assert versions == [2, 3, 4, 5]
        mid = models[0]["id"]
        r = c.post(f"/v1/models/{mid}/sample", json={"context": DRAWER_CONTEXT, "count": 5, "seed": 1, "include_rejected": True}).json()
        sample_ids = [s["id"] for s in r["samples"]] + [x["id"] for x in r["rejected"]]
        why = c.post(f"/v1/models/{mid}/explain", json={"context": DRAWER_CONTEXT, "parameters": BAD_GRASP}).json()
        assert why["accepted"] is False and why["counterfactual"]["verified"] is True
    with make_client(settings) as c:  # a restart finds everything again and does not seed twice
        assert c.get("/health").json()["models"] == 3 + 4
        total = c.get("/v1/experiences?limit=1").json()["total"]
        assert total == 150 + len(drawer_records)
        for sid in sample_ids:
            assert c.get(f"/v1/samples/{sid}/why").status_code == 200
