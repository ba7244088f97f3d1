"""Many clients at once lose no writes; a restart keeps everything."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

from .conftest import DRAWER_CONTEXT, make_client, make_settings


def test_concurrent_writers_lose_nothing(client, drawer_records):
    def post(i):
        return client.post("/v1/experiences", json={"experiences": drawer_records[i : i + 2]}).json()["ids"]

    def sample(i):
        return [s["id"] for s in client.post("/v1/models/1/sample", json={"context": DRAWER_CONTEXT, "seed": i}).json()["samples"]]

    with ThreadPoolExecutor(8) as pool:
        posted = list(pool.map(post, range(0, 40, 2)))
        sampled = list(pool.map(sample, range(24)))
    ids = [i for batch in posted for i in batch]
    assert len(set(ids)) == 40
    assert client.get("/v1/experiences", params={"limit": 1}).json()["total"] == 150 + 40
    assert len({i for batch in sampled for i in batch}) == 24


def test_a_restart_keeps_experiences_models_and_samples(tmp_path, drawer_records):
    settings = make_settings(tmp_path)
    with make_client(settings) as c:
        ids = c.post("/v1/experiences", json={"experiences": drawer_records[:30]}).json()["ids"]
        model = c.post("/v1/models", json={"action": "grasp_handle"}).json()
        sample = c.post(f"/v1/models/{model['id']}/sample", json={"context": DRAWER_CONTEXT, "seed": 0}).json()["samples"][0]
    with make_client(settings) as c:
        assert c.get("/health").json()["experiences"] == 150 + 30  # not seeded twice
        assert c.get(f"/v1/models/{model['id']}").json()["experience_ids"][-30:] == ids
        assert c.get(f"/v1/samples/{sample['id']}").json()["parameters"] == sample["parameters"]
