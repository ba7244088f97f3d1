"""POST /v1/models/transfer: provenance, Beta counts updated by posted outcomes, own model replaces it."""

from __future__ import annotations

from typing import Any

from tests.service.conftest import DRAWER_CONTEXT
from tests.synthetic import grasp_experiences


def _outcome(model_id: int, success: bool) -> dict[str, Any]:
    return {
        "action": "grasp_handle",
        "object": "oven_handle",
        "context": DRAWER_CONTEXT,
        "parameters": {"dx": -0.12, "dy": 0.0, "dz": 0.0},
        "success": success,
        "severity": "none" if success else "failure",
        "model_id": model_id,
    }


def test_transfer_returns_a_model_version_with_provenance_and_words(client: Any) -> None:
    r = client.post("/v1/models/transfer", json={"action": "grasp_handle", "object": "oven_handle"})
    assert r.status_code == 201, r.text
    body = r.json()
    assert body["model"]["object"] == "oven_handle" and body["model"]["version"] == 1 and body["replaces_transfer"] is False
    t = body["transfer"]
    assert t["target"] == {"object": "oven_handle", "class": "OvenHandle"}
    assert t["source"]["object"] == "fridge_handle" and t["source"]["version"] == 1 and isinstance(t["source"]["model_id"], int)
    assert {c["object"] for c in t["candidates"]} == {"drawer_handle", "fridge_handle"}
    assert all({"similarity", "beta", "suitability", "score", "version"} <= set(c) for c in t["candidates"])
    assert body["explanation"].startswith("No model of 'grasp_handle' has been learned for 'oven_handle'")
    doc = client.get(f"/v1/models/{body['model']['id']}/document").json()
    assert doc["metadata"]["transfer"]["source"]["object"] == "fridge_handle"
    s = client.post(f"/v1/models/{body['model']['id']}/sample", json={"context": DRAWER_CONTEXT, "count": 1})
    assert s.status_code == 200, s.text
    assert s.json()["samples"][0]["mode"] == "default"


def test_posted_outcomes_update_the_suitabilities_and_the_choice(client: Any) -> None:
    first = client.post("/v1/models/transfer", json={"action": "grasp_handle", "object": "oven_handle"}).json()
    mid = first["model"]["id"]
    assert client.post("/v1/experiences", json={"experiences": [_outcome(mid, False) for _ in range(3)]}).status_code == 201
    second = client.post("/v1/models/transfer", json={"action": "grasp_handle", "object": "oven_handle"}).json()
    cands = {c["object"]: c for c in second["transfer"]["candidates"]}
    assert cands["fridge_handle"]["beta"]["failures"] == 3 and cands["fridge_handle"]["beta"]["mean"] == 0.2
    assert second["transfer"]["source"]["object"] == "drawer_handle" and second["model"]["version"] == 2
    mid2 = second["model"]["id"]
    client.post("/v1/experiences", json={"experiences": [_outcome(mid2, True), _outcome(mid2, True)]})
    third = client.post("/v1/models/transfer", json={"action": "grasp_handle", "object": "oven_handle"}).json()
    assert {c["object"]: c["beta"]["successes"] for c in third["transfer"]["candidates"]} == {"drawer_handle": 2, "fridge_handle": 0}


def test_enough_own_experiences_replace_the_transfer(client: Any) -> None:
    client.post("/v1/models/transfer", json={"action": "grasp_handle", "object": "oven_handle"})
    own = grasp_experiences(30, seed=4)
    for e in own:
        e["object"] = "oven_handle"
    assert client.post("/v1/experiences", json={"experiences": own}).status_code == 201
    body = client.post("/v1/models/transfer", json={"action": "grasp_handle", "object": "oven_handle", "min_own": 30}).json()
    assert body["replaces_transfer"] is True and body["model"]["n_experiences"] == 30
    assert "replaces the model transferred from 'fridge_handle'" in body["explanation"]
    assert body["transfer"]["replaced_by_own_model"] is True


def test_bad_transfer_requests_name_the_field(client: Any) -> None:
    cases = [
        ({"action": "grasp_handle", "object": "toaster"}, 422, "object"),
        ({"action": "pull", "object": "drawer_handle"}, 409, "object"),
        ({"action": "nope", "object": "oven_handle"}, 422, "action"),
        ({"action": "grasp_handle", "object": "oven_handle", "min_similarity": 2}, 422, "min_similarity"),
        ({"action": "grasp_handle", "object": "oven_handle", "extra": 1}, 422, "extra"),
    ]
    for body, status, field in cases:
        r = client.post("/v1/models/transfer", json=body)
        assert r.status_code == status, (body, r.text)
        assert field in r.json()["detail"]["field"], (body, r.json())
