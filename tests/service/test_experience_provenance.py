"""An experience's ``model_id`` names a stored model of its action (and object, when the model
has one), as /v1/sim/execute requires, and its ``object`` is a name: otherwise the whole batch
is refused naming experiences[i].model_id or experiences[i].object, and nothing is stored."""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .conftest import DRAWER_CONTEXT, GOOD_GRASP, seeded_model_id

GRASP = {"action": "grasp_handle", "object": "drawer_handle", "context": DRAWER_CONTEXT, "parameters": GOOD_GRASP, "success": True}


def _total(client: Any) -> int:
    return int(client.get("/v1/experiences", params={"limit": 1}).json()["total"])


@pytest.fixture(scope="module")
def models(shared_client) -> dict[str, int]:
    """The seeded models: drawer and fridge (grasp_handle, each of its object) and cup (pull)."""
    return {name: seeded_model_id(shared_client, name) for name in ("drawer_handle", "fridge_handle", "cup")}


def _bad(kind: str, models: dict[str, int]) -> tuple[Any, int, str]:
    """A model_id wrong in the way ``kind`` says, the status it answers and words of its message."""
    if kind == "missing":
        return 999_999, 404, "model 999999 not found"
    if kind == "beyond_ids":
        return 2**70, 422, "outside the signed 64-bit range"  # no integer the store could read back exactly
    if kind == "zero":
        return 0, 404, "model 0 not found"
    if kind == "other_action":
        return models["cup"], 422, "of action 'pull'"
    return models["fridge_handle"], 422, "of object 'fridge_handle'"  # the same action, another object


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(n=st.integers(1, 4), data=st.data(), kind=st.sampled_from(["missing", "beyond_ids", "zero", "other_action", "other_object"]))
def test_a_wrong_model_id_refuses_the_whole_batch_naming_it(shared_client, models, n, data, kind):
    records = [dict(GRASP, model_id=models["drawer_handle"]) if data.draw(st.booleans()) else dict(GRASP) for _ in range(n)]
    i = data.draw(st.integers(0, n - 1))
    records[i]["model_id"], status, words = _bad(kind, models)
    before = _total(shared_client)
    r = shared_client.post("/v1/experiences", json={"experiences": records})
    assert r.status_code == status, r.text
    assert r.json()["detail"]["field"] == f"experiences[{i}].model_id" and words in r.json()["detail"]["message"]
    assert _total(shared_client) == before


def test_an_experience_without_an_object_is_refused_for_a_model_of_one(shared_client, models):
    record = {k: v for k, v in GRASP.items() if k != "object"}
    r = shared_client.post("/v1/experiences", json={"experiences": [dict(record, model_id=models["drawer_handle"])]})
    assert r.status_code == 422 and "of no object" in r.json()["detail"]["message"], r.text


def test_a_model_of_the_action_and_object_is_stored_with_the_experience(shared_client, models):
    r = shared_client.post("/v1/experiences", json={"experiences": [dict(GRASP, model_id=models["drawer_handle"]), GRASP]})
    assert r.status_code == 201, r.text
    total = _total(shared_client)
    stored = shared_client.get("/v1/experiences", params={"offset": total - 2, "limit": 2}).json()["experiences"]
    assert [s["id"] for s in stored] == r.json()["ids"] and stored[0]["model_id"] == models["drawer_handle"]


def test_a_model_of_no_object_takes_experiences_of_any_object(client):
    model = client.post("/v1/models", json={"action": "grasp_handle"}).json()
    assert model["object"] is None
    fridge = dict(GRASP, object="fridge_handle", model_id=model["id"])
    assert client.post("/v1/experiences", json={"experiences": [fridge]}).status_code == 201


def test_a_model_name_kept_elsewhere_is_provenance_only(shared_client):
    r = shared_client.post("/v1/experiences", json={"experiences": [dict(GRASP, model_id="drawer_model.json")]})
    assert r.status_code == 201, r.text


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(n=st.integers(1, 4), data=st.data(), name=st.text(alphabet=" \t\n", max_size=3))
def test_an_empty_object_name_refuses_the_batch_naming_it(shared_client, n, data, name):
    records = [dict(GRASP) for _ in range(n)]
    i = data.draw(st.integers(0, n - 1))
    records[i]["object"] = name
    before = _total(shared_client)
    r = shared_client.post("/v1/experiences", json={"experiences": records})
    assert r.status_code == 422, r.text
    assert r.json()["detail"]["field"] == f"experiences[{i}].object" and "must not be empty or blank" in r.json()["detail"]["message"]
    assert _total(shared_client) == before
