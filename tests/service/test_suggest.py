"""POST /v1/models/{id}/suggest: the next parameters to try, safe by the severe labels, and why."""

from __future__ import annotations

import numpy as np

from .conftest import DRAWER_CONTEXT, seeded_model_id


def _suggest(client, mid, **body):
    return client.post(f"/v1/models/{mid}/suggest", json={"context": DRAWER_CONTEXT, **body})


def test_suggestions_are_safe_ranked_and_explained(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    r = _suggest(shared_client, mid, count=3, seed=4, criterion="straddle", batch="top")
    assert r.status_code == 200, r.text
    body = r.json()
    assert len(body["suggestions"]) == 3
    assert body["summary"]["severe_labels"] > 0  # the seeded drawer experiences include severe grasps
    assert 0 < body["summary"]["safe_candidates"] <= body["summary"]["candidates"]
    straddle = [s["success_std"] - abs(s["success_mean"] - 0.5) for s in body["suggestions"]]
    assert straddle == sorted(straddle, reverse=True)
    for s in body["suggestions"]:
        assert set(s["parameters"]) == {"dx", "dy", "dz"}
        assert s["safe"] and s["severe_risk"] + s["severe_risk_std"] <= 0.25
        assert f"predicted severe risk {s['severe_risk']:.2f}" in s["reason"]
        assert ("R accepts" in s["reason"]) == s["accepted"]


def test_suggestions_report_the_models_own_f(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    s = _suggest(shared_client, mid, count=2, seed=3).json()["suggestions"]
    pred = shared_client.post(
        f"/v1/models/{mid}/predict", json={"context": DRAWER_CONTEXT, "parameters": [x["parameters"] for x in s]}
    ).json()["predictions"]
    for x, p in zip(s, pred):
        assert abs(x["success_mean"] - p["success_mean"]) < 1e-9 and abs(x["success_std"] - p["success_std"]) < 1e-9


def test_suggestions_follow_the_seed(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    a, b = (_suggest(shared_client, mid, seed=9).json()["suggestions"] for _ in range(2))
    assert a == b


def test_ucb_ranks_by_optimistic_success(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    body = _suggest(shared_client, mid, count=4, criterion="ucb", kappa=2.0, batch="top").json()
    optimistic = [s["success_mean"] + 2 * s["success_std"] for s in body["suggestions"]]
    assert optimistic == sorted(optimistic, reverse=True)
    assert body["suggestions"][0]["reason"].startswith("F may succeed here")


def test_the_uncertainty_criterion_reports_the_std(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    s = _suggest(shared_client, mid, criterion="std").json()["suggestions"][0]
    assert s["reason"].startswith(f"F is uncertain here: std {s['success_std']:.2f}")


def test_pulling_suggests_durations_by_ucb_given_the_constraints(shared_client):
    mid = seeded_model_id(shared_client, "cup")
    ctx = {"object_position": [0.95, 0.0, 0.75], "goal_position": [0.75, 0.0, 0.75], "edge_distance": 0.3}
    body = shared_client.post(f"/v1/models/{mid}/suggest", json={"context": ctx, "count": 2}).json()
    assert body["summary"]["criterion"] == "ucb"
    assert [set(s["parameters"]) for s in body["suggestions"]] == [{"duration"}] * 2
    assert all(0.0 <= s["parameters"]["duration"] <= 10.0 and s["mode"] == "long" for s in body["suggestions"])


def test_bad_suggest_requests_name_the_field(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    r = _suggest(shared_client, mid, count=0)
    assert r.status_code == 422 and r.json()["detail"]["field"] == "count"
    r = _suggest(shared_client, mid, criterion="greedy")
    assert r.status_code == 422 and r.json()["detail"]["field"] == "criterion"
    r = _suggest(shared_client, mid, count=2, batch="crowd")
    assert r.status_code == 422 and r.json()["detail"]["field"] == "batch"
    r = shared_client.post(f"/v1/models/{mid}/suggest", json={"context": {"handle_min": [0, 0, 0]}})
    assert r.status_code == 422 and r.json()["detail"]["field"].startswith("context")
    assert shared_client.post("/v1/models/999/suggest", json={"context": DRAWER_CONTEXT}).status_code == 404


def _min_gap(suggestions):
    p = np.asarray([list(s["parameters"].values()) for s in suggestions])
    d = np.linalg.norm(p[:, None] - p[None], axis=-1)
    return float(d[np.triu_indices(len(p), 1)].min())


def test_a_batch_spreads_out_and_stays_safe(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    body = _suggest(shared_client, mid, count=6, seed=2, criterion="ucb").json()
    top = _suggest(shared_client, mid, count=6, seed=2, criterion="ucb", batch="top").json()
    assert body["summary"]["batch"] == "believer" and top["summary"]["batch"] == "top"
    assert body["suggestions"][0] == top["suggestions"][0]  # the batch starts with the single best
    s = body["suggestions"]
    assert len({tuple(x["parameters"].values()) for x in s}) == 6
    assert all(x["safe"] for x in s) and all(f"batch pick {i + 1} of 6" in x["reason"] for i, x in enumerate(s) if i)
    assert _min_gap(s) > _min_gap(top["suggestions"])  # the top 6 by ucb cluster at one spot


def test_expected_improvement_is_offered(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    body = _suggest(shared_client, mid, count=2, criterion="ei").json()
    assert body["summary"]["criterion"] == "ei"
    assert body["suggestions"][0]["reason"].startswith("F's success may rise most here")
