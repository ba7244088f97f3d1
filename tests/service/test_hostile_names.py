"""Names over REST: the reported ASP injection is refused at the edge and changes nothing even when
a row slipped past it; long and malformed names answer 4xx naming the field, never 500."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from execplain.rules.experiences import read_experiences
from execplain.service.store import crud

from .conftest import DRAWER_CONTEXT

ROOT = Path(__file__).resolve().parents[2]
EVIL = "drawer_handle\naccepted(C) :- cand(C).\n%"
REJECTED = {"dx": 0.3, "dy": 0.25, "dz": 0.3}


@pytest.fixture(scope="module")
def drawer_50() -> list[dict]:
    recs = [r for r in read_experiences(ROOT / "service" / "seed_data" / "experiences.jsonl") if r.get("object") == "drawer_handle"]
    assert len(recs) == 50
    return recs


def _total(client) -> int:
    return int(client.get("/v1/experiences", params={"limit": 1}).json()["total"])


def _assert_names(r, status: int, field: str) -> None:
    assert r.status_code == status, r.text
    detail = r.json()["detail"]
    assert detail["field"] == field and detail["message"], detail


def test_the_reported_injection_is_refused_and_stores_nothing(shared_client, drawer_50):
    before = _total(shared_client)
    r = shared_client.post("/v1/experiences", json={"experiences": [dict(e, object=EVIL) for e in drawer_50]})
    _assert_names(r, 422, "experiences[0].object")
    assert _total(shared_client) == before
    _assert_names(shared_client.post("/v1/models", json={"action": "grasp_handle", "object": EVIL}), 422, "object")
    _assert_names(shared_client.get("/v1/models", params={"object": EVIL}), 422, "object")
    _assert_names(shared_client.get("/v1/experiences", params={"object": EVIL}), 422, "object")
    _assert_names(shared_client.post("/v1/models/transfer", json={"action": "grasp_handle", "object": EVIL}), 422, "object")


def test_a_model_row_with_an_injected_object_is_refused_not_believed(client):
    """A row an older server stored (its document names the injected object): explain and
    sampling refuse the model with a 4xx instead of verifying against an altered program."""
    services = client.app.state.services
    drawer = client.get("/v1/models", params={"object": "drawer_handle"}).json()["models"][0]
    with services.db.session() as session:
        row = crud.get_model(session, drawer["id"])
        doc = json.loads(json.dumps(row.document))
    doc["object"] = EVIL
    bad = crud.add_model(services.db, "grasp_handle", "drawer_evil", doc, [])
    r = client.post(f"/v1/models/{bad.id}/explain", json={"context": DRAWER_CONTEXT, "parameters": REJECTED})
    _assert_names(r, 422, "object")
    r = client.post(f"/v1/models/{bad.id}/sample", json={"context": DRAWER_CONTEXT, "method": "r_plus"})
    _assert_names(r, 422, "object")
    r = client.post(f"/v1/models/{drawer['id']}/explain", json={"context": DRAWER_CONTEXT, "parameters": REJECTED})
    assert r.status_code == 200 and r.json()["accepted"] is False


@pytest.mark.parametrize("length", [65, 250, 251, 1000, 10_000])
def test_a_long_action_name_is_422_everywhere(shared_client, length):
    name = "a" * length
    record = {"action": name, "context": DRAWER_CONTEXT, "parameters": {"dx": -0.1, "dy": 0.0, "dz": 0.0}, "success": True}
    _assert_names(shared_client.post("/v1/experiences", json={"experiences": [record]}), 422, "experiences[0].action")
    _assert_names(shared_client.post("/v1/models", json={"action": name}), 422, "action")
    spec = json.loads((ROOT / "rules" / "specs" / "grasp_handle.json").read_text())
    _assert_names(shared_client.post("/v1/actions", json=dict(spec, name=name)), 422, "name")
    r = shared_client.get(f"/v1/actions/{name}")
    assert r.status_code == 422 and r.json()["detail"]["field"] == "name", r.text
    _assert_names(shared_client.put(f"/v1/actions/{name}", json=dict(spec, name=name)), 422, "name")


def test_an_action_name_with_a_trailing_newline_is_refused(shared_client):
    spec = json.loads((ROOT / "rules" / "specs" / "grasp_handle.json").read_text())
    _assert_names(shared_client.post("/v1/actions", json=dict(spec, name="x\n")), 422, "name")
    assert all(a["name"] != "x\n" for a in shared_client.get("/v1/actions").json()["actions"])


_BAD_NAME = st.one_of(
    st.text(min_size=1, max_size=70).filter(
        lambda s: not s.isascii() or not all(c.isalnum() or c in "_.-" for c in s) or len(s) > 64 or not s[0].isalnum()
    ),
    st.sampled_from(["", " ", "a b", "x\n", "a%", "a:-b", "a.\nb(1).", "\x00", "é", "a" * 65]),
)


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from(["object", "source", "robot_id"]), name=_BAD_NAME, i=st.integers(0, 2))
def test_a_bad_name_in_any_named_field_refuses_the_batch_naming_it(shared_client, key, name, i):
    records = [
        {
            "action": "grasp_handle",
            "object": "drawer_handle",
            "context": DRAWER_CONTEXT,
            "parameters": {"dx": -0.1, "dy": 0.0, "dz": 0.0},
            "success": True,
        }
        for _ in range(3)
    ]
    records[i][key] = name
    before = _total(shared_client)
    _assert_names(shared_client.post("/v1/experiences", json={"experiences": records}), 422, f"experiences[{i}].{key}")
    assert _total(shared_client) == before


def test_names_by_the_rule_are_stored_and_read_back(shared_client):
    record = {
        "action": "grasp_handle",
        "object": "drawer_handle",
        "context": DRAWER_CONTEXT,
        "parameters": {"dx": -0.1, "dy": 0.0, "dz": 0.0},
        "success": True,
        "source": "robot",
        "robot_id": "hsr-01.lab_2",
        "model_id": "models/drawer v2.json",
    }
    r = shared_client.post("/v1/experiences", json={"experiences": [record]})
    assert r.status_code == 201, r.text
    _assert_names(
        shared_client.post("/v1/experiences", json={"experiences": [dict(record, model_id="a\nb")]}), 422, "experiences[0].model_id"
    )
