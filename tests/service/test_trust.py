"""Over REST: the severity model's risk per sample and its bound, and nothing outside the spec accepted."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.synthetic import grasp_experiences

from .conftest import DRAWER_CONTEXT, GOOD_GRASP


@pytest.fixture(scope="module")
def severe_model(shared_client) -> int:
    """A drawer model learned over REST from the seeded experiences (which hold severe failures)."""
    r = shared_client.post("/v1/models", json={"action": "grasp_handle", "object": "drawer_handle"})
    assert r.status_code == 201, r.text
    return int(r.json()["id"])


def _no_nan(text: str) -> None:
    json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in the answer"))
    assert "nan" not in text.lower().replace("nanos", "")


def test_each_sample_reports_its_severe_risk_within_the_bound(shared_client, severe_model):
    r = shared_client.post(f"/v1/models/{severe_model}/sample", json={"context": DRAWER_CONTEXT, "count": 5, "seed": 0})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["summary"]["max_severe_risk"] == 0.25
    assert all(0.0 <= s["severe_risk"] <= 0.25 for s in body["samples"])


def test_a_tighter_bound_refuses_more_candidates_and_counts_them(shared_client, severe_model):
    body = {"context": DRAWER_CONTEXT, "count": 5, "seed": 0, "max_severe_risk": 0.001}
    r = shared_client.post(f"/v1/models/{severe_model}/sample", json=body)
    if r.status_code == 200:
        assert all(s["severe_risk"] <= 0.001 for s in r.json()["samples"])
    else:  # every candidate too risky: a 4xx that counts the refusals
        assert r.status_code == 422 and "severe risk above max_severe_risk" in r.text


@pytest.mark.parametrize("bad", [1.5, -0.1, "high"])
def test_a_bad_max_severe_risk_is_a_422_naming_the_field(shared_client, severe_model, bad):
    for path, extra in (("sample", {}), ("explain", {"parameters": GOOD_GRASP})):
        r = shared_client.post(f"/v1/models/{severe_model}/{path}", json={"context": DRAWER_CONTEXT, "max_severe_risk": bad, **extra})
        assert r.status_code == 422, r.text
        assert "max_severe_risk" in json.dumps(r.json()["detail"])


@pytest.mark.parametrize("dx", [-5.0, -1e308, 1e308, 0.41])
def test_explain_never_accepts_parameters_outside_their_bounds_and_names_them(shared_client, severe_model, dx):
    r = shared_client.post(f"/v1/models/{severe_model}/explain", json={"context": DRAWER_CONTEXT, "parameters": {**GOOD_GRASP, "dx": dx}})
    assert r.status_code == 200, r.text
    _no_nan(r.text)
    e = r.json()
    assert e["accepted"] is False
    assert any(x.startswith("dx = ") and "outside its bounds [-0.4, 0.4]" in x for x in e["refusals"])
    assert math.isfinite(e["success_mean"]) and math.isfinite(e["success_std"])


def test_predict_marks_out_of_bounds_parameters_not_accepted_without_nan(shared_client, severe_model):
    params = [GOOD_GRASP, {**GOOD_GRASP, "dx": -1e308}]
    r = shared_client.post(f"/v1/models/{severe_model}/predict", json={"context": DRAWER_CONTEXT, "parameters": params})
    assert r.status_code == 200, r.text
    _no_nan(r.text)
    good, far = r.json()["predictions"]
    assert good["accepted"] and not good["reasons"] and good["severe_risk"] is not None
    assert not far["accepted"] and far["reasons"][0].startswith("dx = ")


def test_diagnose_and_explain_of_a_risky_grasp_say_risk_is_the_reason(shared_client, severe_model):
    risky = {"dx": 0.0, "dy": 0.0, "dz": 0.0}  # at the handle itself: the seeded severe failures are there
    e = shared_client.post(f"/v1/models/{severe_model}/explain", json={"context": DRAWER_CONTEXT, "parameters": risky}).json()
    assert e["severe_risk"] is not None
    if e["severe_risk"] > 0.25:
        assert not e["accepted"] and any("predicted severe risk" in x for x in e["refusals"])
    d = shared_client.post(f"/v1/models/{severe_model}/diagnose", json={"context": DRAWER_CONTEXT, "parameters": risky})
    assert d.status_code == 200, d.text
    _no_nan(d.text)


def test_non_finite_parameters_are_a_422_naming_the_parameter(shared_client, severe_model):
    raw = json.dumps({"context": DRAWER_CONTEXT, "parameters": {"dx": 0.123456, "dy": 0.0, "dz": 0.0}}).replace("0.123456", "NaN")
    for path in ("explain", "diagnose"):
        r = shared_client.post(f"/v1/models/{severe_model}/{path}", content=raw, headers={"Content-Type": "application/json"})
        assert 400 <= r.status_code < 500, r.text
        assert "dx" in json.dumps(r.json()["detail"])


def test_the_severe_map_is_drawn_for_a_model_with_s_and_refused_without(shared_client, severe_model):
    assert shared_client.get(f"/v1/models/{severe_model}").json()["severity_model"] is True
    r = shared_client.get(f"/v1/models/{severe_model}/plots/severe_map.png")
    assert r.status_code == 200 and r.content[:4] == b"\x89PNG"
    gentle = [e for e in grasp_experiences(40, seed=8) if e["severity"] != "severe"]  # no severe failure: no S
    gentle = [{**e, "object": "gentle_handle"} for e in gentle]
    assert shared_client.post("/v1/experiences", json={"experiences": gentle}).status_code == 201
    learned = shared_client.post("/v1/models", json={"action": "grasp_handle", "object": "gentle_handle"})
    assert learned.status_code == 201 and learned.json()["severity_model"] is False, learned.text
    r = shared_client.get(f"/v1/models/{learned.json()['id']}/plots/severe_map.png")
    assert r.status_code == 409 and r.json()["detail"]["field"] == "model_id"


ROOT_ACTION = {
    "name": "toy_root",
    "kind": "free",
    "context": [{"name": "c", "size": 1}],
    "parameters": [{"name": "a", "low": -2.0, "high": 2.0}],
    "features": [{"name": "a", "expr": "a"}],
    "relations": [{"name": "shallow", "expr": "sqrt(c - a)", "op": "<", "threshold": 0.5}],
}


def test_why_answers_for_every_stored_sample_of_a_model_whose_relation_can_be_undefined(client):
    """sqrt(c - a) is not a number for a > c: such a literal is violated with a reason, never a 500."""
    assert client.post("/v1/actions", json=ROOT_ACTION).status_code == 201
    a = np.random.default_rng(0).uniform(-2.0, 2.0, 60)
    records = [{"action": "toy_root", "context": {"c": 1.0}, "parameters": {"a": float(v)}, "success": bool(v < 0.5)} for v in a]
    assert client.post("/v1/experiences", json={"experiences": records}).status_code == 201
    mid = client.post("/v1/models", json={"action": "toy_root"}).json()["id"]
    r = client.post(f"/v1/models/{mid}/sample", json={"context": {"c": 1.0}, "count": 3, "seed": 0, "include_rejected": True})
    assert r.status_code == 200, r.text
    ids = [s["id"] for s in r.json()["samples"]] + [x["id"] for x in r.json()["rejected"] if x["id"] is not None]
    for i in ids:
        why = client.get(f"/v1/samples/{i}/why")
        assert why.status_code == 200, why.text
        _no_nan(why.text)
    e = client.post(f"/v1/models/{mid}/explain", json={"context": {"c": 1.0}, "parameters": {"a": 1.5}})
    assert e.status_code == 200 and not e.json()["accepted"]
    lit = next(x for x in e.json()["literals"] if x["relation"] == "shallow")
    assert lit["finite"] is False and lit["quantity"]["value"] is None
