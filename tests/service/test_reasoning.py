"""Sample, predict, explain, diagnose, and the stored samples' why."""

from __future__ import annotations

import json
from pathlib import Path

from execplain.reasoning.model import ExecutionModel
from execplain.reasoning.sample import sample_parameters
from execplain.reasoning.samplers import Algorithm2, Guided, sampler_for

from .conftest import BAD_GRASP, DRAWER_CONTEXT, GOOD_GRASP, seeded_model_id


def _sample(client, mid, **body):
    return client.post(f"/v1/models/{mid}/sample", json={"context": DRAWER_CONTEXT, **body})


def test_samples_come_with_explanations_on_request_and_stored_ids(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    r = _sample(shared_client, mid, count=3, seed=1, include_rejected=True, explain=True)
    assert r.status_code == 200, r.text
    body = r.json()
    assert len(body["samples"]) == 3
    for s in body["samples"]:
        assert set(s["parameters"]) == {"dx", "dy", "dz"}
        assert s["explanation"]["accepted"] is True
        stored = shared_client.get(f"/v1/samples/{s['id']}").json()
        assert stored["accepted"] and stored["parameters"] == s["parameters"]
    summary = body["summary"]
    assert summary["candidates"] == 3 + summary["rejected"]
    assert summary["stored_rejected"] == len(body["rejected"]) == summary["rejected"]
    assert sum(summary["by_literal"].values()) >= summary["rejected"]


def test_without_explain_the_explanation_is_null_and_why_gives_it(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    lazy = _sample(shared_client, mid, seed=4).json()["samples"][0]
    eager = _sample(shared_client, mid, seed=4, explain=True).json()["samples"][0]
    assert lazy["explanation"] is None and lazy["parameters"] == eager["parameters"]
    assert shared_client.get(f"/v1/samples/{lazy['id']}/why").json()["explanation"] == eager["explanation"]


def test_the_same_seed_gives_the_same_samples(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    a, b = (_sample(shared_client, mid, seed=7).json()["samples"][0] for _ in range(2))
    assert a["parameters"] == b["parameters"] and a["id"] != b["id"]


def _with_rejections(client, mid, include_rejected=True):
    for seed in range(50):
        body = _sample(client, mid, count=10, seed=seed, include_rejected=include_rejected).json()
        if body["summary"]["rejected"]:
            return body
    raise AssertionError("no seed gave a rejection")


def test_why_a_rejected_candidate_was_rejected(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    body = _with_rejections(shared_client, mid)
    rej = next(r for r in body["rejected"] if r["violated"])  # rejected by literals (guided also rejects by F)
    why = shared_client.get(f"/v1/samples/{rej['id']}/why").json()
    assert why["status"] == "rejected" and why["reasons"] == rej["reasons"]
    assert why["explanation"]["accepted"] is False
    assert why["explanation"]["violated"]
    accepted = shared_client.get(f"/v1/samples/{body['samples'][0]['id']}/why").json()
    assert accepted["status"] == "accepted" and accepted["explanation"]["accepted"] is True


def test_a_sample_request_stores_one_row_per_returned_sample_unless_it_asks_for_the_rejected(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    body = _with_rejections(shared_client, mid, include_rejected=False)
    assert body["rejected"] == [] and body["summary"]["stored_rejected"] == 0 and body["summary"]["rejected"] > 0
    ids = [s["id"] for s in body["samples"]]
    assert ids == list(range(ids[0], ids[0] + len(ids)))
    after = _sample(shared_client, mid, count=1, seed=1).json()["samples"][0]["id"]
    assert after == ids[-1] + 1  # no rejected rows in between
    listed = _sample(shared_client, mid, count=10, seed=body["summary"]["seed"], include_rejected=True).json()
    assert listed["summary"]["stored_rejected"] == len(listed["rejected"]) == listed["summary"]["rejected"]
    assert [r["id"] for r in listed["rejected"]] == list(
        range(listed["samples"][-1]["id"] + 1, listed["samples"][-1]["id"] + 1 + len(listed["rejected"]))
    )


def test_unverified_sampling_is_the_r_minus_variant(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    body = _sample(shared_client, mid, verify=False, seed=2).json()
    assert body["summary"]["verified"] is False and body["samples"][0]["explanation"] is None
    assert body["summary"]["method"] == "r_minus"


def test_the_method_is_named_and_guided_is_the_default(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    for method in ("guided", "r_plus", "r_minus"):
        body = _sample(shared_client, mid, method=method, seed=3, count=4).json()
        assert body["summary"]["method"] == method and len(body["samples"]) == 4
    default = _sample(shared_client, mid, seed=3, count=4).json()
    assert default["summary"]["method"] == "guided"
    assert all(s["success_mean"] >= 0.5 for s in default["samples"])
    why = shared_client.get(f"/v1/samples/{default['samples'][0]['id']}/why").json()
    assert why["status"] == "accepted" and "guided" in why["reasons"][0] and "F >= tau" in why["reasons"][0]


def test_rejections_by_f_are_named_in_the_summary_and_why(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    body = _sample(shared_client, mid, count=10, seed=4, include_rejected=True).json()
    assert any(k.startswith(("F below tau", "outranked")) for k in body["summary"]["by_literal"])
    by_f = next(r for r in body["rejected"] if r["reasons"] and r["reasons"][0].startswith(("F below tau", "outranked")))
    stored = shared_client.get(f"/v1/samples/{by_f['id']}").json()
    assert stored["success_mean"] is not None and stored["success_std"] is not None
    why = shared_client.get(f"/v1/samples/{by_f['id']}/why").json()
    assert why["status"] == "rejected" and "F = " in why["reasons"][0] and why["explanation"]["success_check"]["tau"] == 0.5


def test_candidates_beyond_fs_training_data_are_named_and_explained(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    body = _sample(shared_client, mid, count=10, seed=4, include_rejected=True).json()
    beyond = [r for r in body["rejected"] if any(x.endswith("the range the robot tried") for x in r["reasons"])]
    assert beyond and any(k.endswith("the range the robot tried") for k in body["summary"]["by_literal"])
    why = shared_client.get(f"/v1/samples/{beyond[0]['id']}/why").json()
    assert why["status"] == "rejected" and any(x.endswith("the range the robot tried") for x in why["reasons"])
    assert "outside the range the robot tried" in why["explanation"]["text"]


def test_the_first_guided_over_rest_equals_the_python_api(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")  # the shipped seed model
    model = ExecutionModel.from_json(json.loads(Path("service/seed_data/models/drawer_handle.json").read_text()))
    for options in ({"robust_step": 0, "within_data": False}, {}):
        body = _sample(shared_client, mid, count=4, seed=7, **options).json()
        want = sample_parameters(model, DRAWER_CONTEXT, sampler_for(**options), count=4, seed=7)
        assert [s["parameters"] for s in body["samples"]] == [s.parameters for s in want.samples]
        stored = shared_client.get(f"/v1/samples/{body['samples'][0]['id']}/why").json()
        assert stored["reasons"][0].endswith(
            "group by F at the candidate"
            if options
            else "group within the range the robot tried by F's worst mean within 0.5 length scales"
        )
        assert (body["summary"]["robust_step"], body["summary"]["within_data"]) == ((0.0, False) if options else (0.5, True))
    for bad, field in (
        ({"robust_step": -1}, "robust_step"),
        ({"robust_step": 0.5, "method": "r_plus"}, "robust_step"),
        ({"within_data": False, "method": "r_minus"}, "within_data"),
        ({"robust_step": "x"}, "robust_step"),
    ):
        r = _sample(shared_client, mid, **bad)
        assert r.status_code == 422 and field in r.text, (bad, r.text)


def test_contradicting_method_and_verify_is_422(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    r = _sample(shared_client, mid, method="guided", verify=False)
    assert r.status_code == 422 and r.json()["detail"]["field"] == "verify"
    r = _sample(shared_client, mid, method="best")
    assert r.status_code == 422 and "method" in r.text


def test_unknown_sample_is_404(shared_client):
    assert shared_client.get("/v1/samples/999999").status_code == 404
    assert shared_client.get("/v1/samples/999999/why").status_code == 404


def test_sampling_an_unknown_model_is_404(shared_client):
    assert _sample(shared_client, 4242).status_code == 404


def test_a_missing_context_field_is_422_naming_it(shared_client):
    r = shared_client.post("/v1/models/1/sample", json={"context": {"handle_min": [0.7, 0.0, 0.5]}})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "context.handle_max"


def test_bad_sample_options_are_422(shared_client):
    for body in ({"count": 0}, {"count": 10**6}, {"tau": 2}, {"seed": -1}, {"count": "3"}, {"colour": 1}):
        assert _sample(shared_client, 1, **body).status_code == 422, body


def test_sampling_that_cannot_succeed_is_409_with_by_literal(shared_client):
    huge = {"handle_min": [0.0, -5.0, 0.0], "handle_max": [1.0, 5.0, 5.0]}  # the gripper can never be in front of it
    r = shared_client.post("/v1/models/1/sample", json={"context": huge})
    assert r.status_code == 409
    assert r.json()["detail"]["code"] == "sampling_failed" and "by_literal" in r.json()["detail"]


def test_predict_gives_mean_and_std_per_parameter_set(shared_client):
    r = shared_client.post("/v1/models/1/predict", json={"context": DRAWER_CONTEXT, "parameters": [GOOD_GRASP, BAD_GRASP]})
    assert r.status_code == 200
    good, bad = r.json()["predictions"]
    assert good["success_mean"] > bad["success_mean"] and good["success_std"] >= 0


def test_predict_with_wrong_parameter_names_is_422(shared_client):
    r = shared_client.post("/v1/models/1/predict", json={"context": DRAWER_CONTEXT, "parameters": [{"dx": 0, "dq": 0, "dz": 0}]})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "parameters[0]"


def test_explain_accepted_and_rejected_parameters(shared_client):
    ok = shared_client.post("/v1/models/1/explain", json={"context": DRAWER_CONTEXT, "parameters": GOOD_GRASP}).json()
    assert ok["accepted"] is True and ok["literals"]
    bad = shared_client.post("/v1/models/1/explain", json={"context": DRAWER_CONTEXT, "parameters": BAD_GRASP}).json()
    assert bad["accepted"] is False and bad["violated"] and bad["text"]
    assert bad["counterfactual"] is not None


def test_explain_with_a_wrong_dimension_is_422(shared_client):
    ctx = {"handle_min": [0.7, 0.0], "handle_max": [0.8, 0.1, 0.6]}
    r = shared_client.post("/v1/models/1/explain", json={"context": ctx, "parameters": GOOD_GRASP})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "context.handle_min"


def test_diagnose_a_failure_by_violation(shared_client):
    r = shared_client.post(
        "/v1/models/1/diagnose",
        json={"context": DRAWER_CONTEXT, "parameters": BAD_GRASP, "outcome": {"success": False, "severity": "severe"}},
    )
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["method"] == "violation" and body["diagnoses"]
    assert body["correction"] is None or body["correction"]["verified"] in (True, False)


def test_diagnose_a_failure_that_satisfies_the_model_by_falsification(shared_client):
    body = shared_client.post("/v1/models/1/diagnose", json={"context": DRAWER_CONTEXT, "parameters": GOOD_GRASP}).json()
    assert body["method"] == "falsification"


def test_a_context_in_an_unlearned_mode_is_409(client, pull_records):
    short_only = [r for r in pull_records if r["context"]["object_position"][0] - r["context"]["goal_position"][0] < 0.15]
    short_only = [dict(r, object="mug") for r in short_only]
    assert client.post("/v1/experiences", json={"experiences": short_only}).status_code == 201
    mid = client.post("/v1/models", json={"action": "pull", "object": "mug"}).json()["id"]
    far = {"object_position": [0.8, 0.0, 0.78], "goal_position": [0.45, 0.0, 0.78], "edge_distance": 0.7}
    r = client.post(f"/v1/models/{mid}/sample", json={"context": far})
    assert r.status_code == 409 and r.json()["detail"]["code"] == "mode_not_learned"


def test_why_judges_f_against_the_tau_of_the_request(shared_client):
    """A candidate F rejected at tau 0.9 is explained at tau 0.9 (not the default 0.5), so the
    explanation agrees with the stored reason; and a lazily explained sample matches an eager one."""
    mid = seeded_model_id(shared_client, "drawer_handle")
    body = _sample(shared_client, mid, count=2, seed=7, tau=0.9, include_rejected=True).json()
    by_f = [r for r in body["rejected"] if r["reasons"][0].startswith("F below tau")]
    assert by_f, "the seeded request has candidates F rejected"
    for r in by_f[:3]:
        why = shared_client.get(f"/v1/samples/{r['id']}/why").json()
        check = why["explanation"]["success_check"]
        assert check["tau"] == 0.9 and check["meets_tau"] is False
        assert why["explanation"]["f_doubts"] or not why["explanation"]["accepted"]
        assert shared_client.get(f"/v1/samples/{r['id']}").json()["tau"] == 0.9
    lazy = body["samples"][0]
    eager = _sample(shared_client, mid, count=2, seed=7, tau=0.9, explain=True).json()["samples"][0]
    assert shared_client.get(f"/v1/samples/{lazy['id']}/why").json()["explanation"] == eager["explanation"]


def test_strategy_objects_equal_the_method_strings_through_rest(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    model = ExecutionModel.from_json(json.loads(Path("service/seed_data/models/drawer_handle.json").read_text()))
    cases = [
        ({"method": "r_plus"}, Algorithm2()),
        ({"verify": False}, Algorithm2(verify=False)),
        ({}, Guided()),
        ({"method": "guided", "tau": 0.8, "robust_step": 1.0}, Guided(tau=0.8, robust_step=1.0)),
    ]
    for options, strategy in cases:
        body = _sample(shared_client, mid, count=3, seed=11, **options).json()
        want = sample_parameters(model, DRAWER_CONTEXT, strategy, count=3, seed=11)
        assert [s["parameters"] for s in body["samples"]] == [s.parameters for s in want.samples], options
        assert {k: body["summary"][k] for k in strategy.to_json()} == strategy.to_json()
