"""The simulated world over REST: POST /v1/sim/execute and /v1/sim/experiments take `world`."""

from __future__ import annotations

import base64
from typing import Any

import pytest

from execplain.sim.scenarios import DEFAULT_WORLD

from .conftest import make_client, make_settings, seeded_model_id


def test_an_unknown_world_is_422_naming_world(shared_client: Any) -> None:
    for route in ("/v1/sim/execute", "/v1/sim/experiments"):
        r = shared_client.post(route, json={"scenario": "pull_cup", "world": "moon"})
        assert r.status_code == 422, r.text
        assert r.json()["detail"]["field"] == "world" and "panda" in r.json()["detail"]["message"]


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
def test_an_episode_in_the_panda_world_reports_the_arm_and_shows_it(shared_client: Any) -> None:
    r = shared_client.post("/v1/sim/execute", json={"scenario": "drawer_handle", "world": "panda", "seed": 2, "snapshot": True})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["diagnostics"]["world"] == "panda"
    assert {"ik_error_m", "estimate_error_m", "contacts", "reason"} <= set(body["diagnostics"])
    assert base64.b64decode(body["snapshot_png_base64"]).startswith(b"\x89PNG")


def test_the_world_defaults_to_the_registrys_the_panda(shared_client: Any) -> None:
    body = shared_client.post("/v1/sim/execute", json={"scenario": "pull_cup", "parameters": {"duration": 0.4}, "seed": 1}).json()
    assert body["diagnostics"]["world"] == DEFAULT_WORLD == "panda"
    assert [w["name"] for w in shared_client.get("/v1/sim/worlds").json() if w["default"]] == ["panda"]


def test_a_models_episode_runs_in_the_models_own_world_and_says_when_it_does_not(shared_client: Any) -> None:
    client = shared_client  # seeded with the floating world's shipped models: their metadata name that world
    mid = seeded_model_id(client, "cup")
    assert client.get(f"/v1/models/{mid}").json()["metadata"]["world"] == "floating"
    own = client.post("/v1/sim/execute", json={"scenario": "pull_cup", "model_id": mid, "parameters": {"duration": 0.4}}).json()
    assert own["world"] == own["model_world"] == own["diagnostics"].get("world", "floating") == "floating"
    assert own["note"] is None
    other = client.post(
        "/v1/sim/execute", json={"scenario": "pull_cup", "model_id": mid, "parameters": {"duration": 0.4}, "world": "panda"}
    ).json()
    assert other["world"] == other["diagnostics"]["world"] == "panda" and other["model_world"] == "floating"
    assert other["note"] == f"model {mid} was learned in the floating world; this episode ran in the panda world"


def test_the_shipped_models_record_the_default_world(tmp_path: Any) -> None:
    with make_client(make_settings(tmp_path, seed_dir=None)) as client:  # the packaged seed data
        for obj in ("drawer_handle", "fridge_handle", "cup"):
            model = client.get(f"/v1/models/{seeded_model_id(client, obj)}").json()
            assert model["metadata"]["world"] == DEFAULT_WORLD and model["metadata"]["source"] == "execplain seed"
