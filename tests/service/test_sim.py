"""POST /v1/sim/execute (one PyBullet episode in a worker process) and experiments as jobs."""

from __future__ import annotations

import base64
import time

import pytest

from execplain.sim.scenarios import SCENARIO_NAMES, SCENARIOS

from .conftest import seeded_model_id


def test_an_episode_with_given_parameters(shared_client):
    r = shared_client.post(
        "/v1/sim/execute", json={"scenario": "pull_cup", "parameters": {"duration": 0.4}, "seed": 1, "world": "floating"}
    )
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["experience"]["action"] == "pull" and body["experience"]["parameters"] == {"duration": 0.4}
    assert body["success"] == body["experience"]["success"] and body["experience_id"] is None


def test_an_episode_sampled_from_a_model_is_recorded_with_a_snapshot(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    r = shared_client.post(
        "/v1/sim/execute",
        json={"scenario": "drawer_handle", "model_id": mid, "seed": 4, "record": True, "snapshot": True, "world": "floating"},
    )
    assert r.status_code == 200, r.text
    body = r.json()
    assert base64.b64decode(body["snapshot_png_base64"]).startswith(b"\x89PNG")
    stored = shared_client.get("/v1/experiences", params={"limit": 1, "offset": body["experience_id"] - 1}).json()["experiences"][0]
    assert stored["id"] == body["experience_id"] and stored["model_id"] == mid
    sampled = shared_client.get(f"/v1/samples/{body['sample_id']}").json()["parameters"]
    assert sampled == pytest.approx(body["experience"]["parameters"], abs=1e-5)  # the executor logs 5 decimals


def test_an_episode_with_the_training_sampler(shared_client):
    body = shared_client.post("/v1/sim/execute", json={"scenario": "fridge_handle", "world": "floating"}).json()
    assert body["experience"]["object"] == "fridge_handle"


def test_a_model_of_another_action_is_422(shared_client):
    mid = seeded_model_id(shared_client, "cup")
    r = shared_client.post("/v1/sim/execute", json={"scenario": "drawer_handle", "model_id": mid, "world": "floating"})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "model_id"


def test_recording_another_objects_model_is_refused_before_the_episode_runs(shared_client):
    """A drawer model may be tried on the fridge (transfer), but the recorded experience would
    name a model of another object: 422 at once, nothing executed or stored."""
    mid = seeded_model_id(shared_client, "drawer_handle")
    before = shared_client.get("/v1/experiences", params={"limit": 1}).json()["total"]
    r = shared_client.post("/v1/sim/execute", json={"scenario": "fridge_handle", "model_id": mid, "record": True, "world": "floating"})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "model_id" and "fridge_handle" in r.json()["detail"]["message"]
    assert shared_client.get("/v1/experiences", params={"limit": 1}).json()["total"] == before
    tried = shared_client.post("/v1/sim/execute", json={"scenario": "fridge_handle", "model_id": mid, "seed": 2, "world": "floating"})
    assert tried.status_code == 200 and tried.json()["experience_id"] is None


def test_parameters_are_checked_before_execution(shared_client):
    r = shared_client.post("/v1/sim/execute", json={"scenario": "pull_cup", "parameters": {"dx": 0.1}})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "parameters"
    r = shared_client.post("/v1/sim/execute", json={"scenario": "pull_cup", "parameters": {"duration": 1e6}})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "parameters.duration"
    assert shared_client.post("/v1/sim/execute", json={"scenario": "moon_landing"}).status_code == 422


@pytest.mark.slow  # an experiment job in a worker process
def test_an_experiment_runs_as_a_job_and_records_its_model(shared_client):
    r = shared_client.post(
        "/v1/sim/experiments", json={"scenario": "pull_cup", "n_train": 24, "n_eval": 2, "seed": 5, "record": True, "world": "floating"}
    )
    assert r.status_code == 202
    job_id = r.json()["job_id"]
    deadline = time.monotonic() + 60
    seen = []
    while True:
        job = shared_client.get(f"/v1/jobs/{job_id}").json()
        if job["status"] in ("succeeded", "failed") or time.monotonic() > deadline:
            break
        assert 0.0 <= job["progress"] <= 1.0
        seen.append(job["progress"])
        time.sleep(0.05)
    assert job["status"] == "succeeded", job
    assert seen == sorted(seen) and any(0.0 < p < 1.0 for p in seen), seen  # progress is reported while it runs
    assert job["progress"] == 1.0 and job["result"]["summary"]["train"]["trials"] == 24
    model = shared_client.get(f"/v1/models/{job['result']['model_id']}").json()
    assert model["object"] == "cup" and model["version"] >= 2 and len(model["experience_ids"]) == 24


def test_an_unknown_job_is_404(shared_client):
    assert shared_client.get("/v1/jobs/nope").status_code == 404


def test_every_simulated_scenario_is_offered_over_rest(shared_client):
    """The REST enum is the simulator's scenario list (the transfer targets included), and an
    episode of a scenario only the transfer experiments used runs."""

    doc = shared_client.get("/openapi.json").json()
    assert tuple(doc["components"]["schemas"]["ExecuteRequest"]["properties"]["scenario"]["enum"]) == SCENARIO_NAMES
    r = shared_client.post("/v1/sim/execute", json={"scenario": "oven_handle", "seed": 1, "world": "floating"})
    assert r.status_code == 200 and r.json()["experience"]["object"] == "oven_handle"


def test_the_scenarios_route_lists_the_registry(shared_client):
    r = shared_client.get("/v1/sim/scenarios")
    assert r.status_code == 200
    assert r.json() == [s.to_json() for s in SCENARIOS.values()]
    assert {"name": "pull_mug", "action": "pull", "object": "mug"}.items() <= r.json()[5].items()


def test_an_unknown_world_is_422_naming_the_field(shared_client):
    r = shared_client.post("/v1/sim/execute", json={"scenario": "pull_cup", "world": "moon"})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "world"
