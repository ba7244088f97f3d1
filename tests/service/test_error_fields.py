"""REST errors name the field at fault in the core's words: a diagnosis outcome answers as the
CLI's check (reasoning.diagnose.check_outcome) does; learning that finds no usable experiences
names the field that chose them; a spec missing a key (or with an unknown one) names that key;
two Idempotency-Key headers are refused naming the header."""

from __future__ import annotations

import json
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from execplain.reasoning.diagnose import check_outcome
from execplain.rules.errors import InputError
from execplain.rules.spec_keys import SPEC_KEYS

from .conftest import BAD_GRASP, DRAWER_CONTEXT, GOOD_GRASP, make_client, make_settings

GRASP = {"action": "grasp_handle", "object": "drawer_handle", "context": DRAWER_CONTEXT, "parameters": GOOD_GRASP, "success": True}
VALUES = st.sampled_from([True, False, None, "none", "failure", "severe", "bad", 0, 1.5, [], {}])
OUTCOMES = st.one_of(
    st.dictionaries(st.sampled_from(["success", "severity", "succes", "Severity", "why"]), VALUES, max_size=3),
    VALUES,
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(outcome=OUTCOMES)
def test_a_diagnosis_outcome_answers_as_the_core_checks_it(shared_client, outcome):
    r = shared_client.post("/v1/models/1/diagnose", json={"context": DRAWER_CONTEXT, "parameters": BAD_GRASP, "outcome": outcome})
    try:
        check_outcome(outcome)
    except InputError as exc:
        assert r.status_code == 422, r.text
        assert r.json()["detail"] == {"field": exc.field, "message": exc.message, "code": "invalid"}
    else:
        assert r.status_code == 200, r.text


@pytest.mark.parametrize(
    "outcome, field, message",
    [
        ({"succes": False}, "outcome.succes", "unknown field; expected success or severity"),
        ({"severity": "bad"}, "outcome.severity", 'expected one of none, failure, severe, got "bad"'),
    ],
)
def test_a_misspelt_outcome_key_or_unknown_severity_gets_the_cli_s_words(shared_client, outcome, field, message):
    r = shared_client.post("/v1/models/1/diagnose", json={"context": DRAWER_CONTEXT, "parameters": BAD_GRASP, "outcome": outcome})
    assert r.status_code == 422 and r.json()["detail"] == {"field": field, "message": message, "code": "invalid"}


def test_learning_for_an_object_without_experiences_names_the_object(shared_client):
    r = shared_client.post("/v1/models", json={"action": "grasp_handle", "object": "spaceship"})
    assert r.status_code == 409 and r.json()["detail"]["field"] == "object", r.text


def test_learning_from_failures_only_names_the_field_that_chose_them(tmp_path):
    failure = dict(GRASP, parameters=BAD_GRASP, success=False, severity="failure")
    with make_client(make_settings(tmp_path, seed_on_start=False)) as c:
        assert c.post("/v1/experiences", json={"experiences": [failure] * 3}).status_code == 201
        models_before = c.get("/v1/models").json()["total"]
        for body, field in (({"action": "grasp_handle"}, "action"), ({"action": "grasp_handle", "object": "drawer_handle"}, "object")):
            r = c.post("/v1/models", json=body)
            assert r.status_code == 409, r.text
            assert r.json()["detail"]["field"] == field and "are failures" in r.json()["detail"]["message"]
        assert c.get("/v1/models").json()["total"] == models_before


@pytest.fixture(scope="module")
def spec_doc(shared_client) -> dict[str, Any]:
    return dict(shared_client.get("/v1/actions/grasp_handle").json()["spec"], name="grasp_again")


REQUIRED = [k for k, key in SPEC_KEYS["action"].items() if key.required]


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(drop=st.lists(st.sampled_from(REQUIRED), min_size=1, unique=True))
def test_a_spec_missing_keys_is_422_naming_the_first_one_the_core_checks(shared_client, spec_doc, drop):
    doc = {k: v for k, v in spec_doc.items() if k not in drop}
    before = len(shared_client.get("/v1/actions").json()["actions"])
    r = shared_client.post("/v1/actions", json=doc)
    first = next(k for k in REQUIRED if k in drop)  # the core checks required keys in its table's order
    assert r.status_code == 422, r.text
    assert r.json()["detail"] == {"field": first, "message": f"missing key {first!r}", "code": "invalid"}
    assert len(shared_client.get("/v1/actions").json()["actions"]) == before


def test_a_spec_with_an_unknown_key_names_it(shared_client, spec_doc):
    r = shared_client.post("/v1/actions", json=dict(spec_doc, paramters=[]))
    assert r.status_code == 422 and r.json()["detail"]["field"] == "paramters", r.text
    assert r.json()["detail"]["message"].startswith("unknown key 'paramters'")


def test_a_put_spec_missing_a_key_names_it(shared_client, spec_doc):
    doc = {k: v for k, v in spec_doc.items() if k != "parameters"}
    r = shared_client.put("/v1/actions/grasp_again", json=doc)
    assert r.status_code == 422 and r.json()["detail"]["field"] == "parameters", r.text


@pytest.mark.parametrize(
    "path, body",
    [
        ("/v1/experiences", {"experiences": [GRASP]}),
        ("/v1/models", {"action": "grasp_handle", "object": "drawer_handle"}),
        ("/v1/models/1/sample", {"context": DRAWER_CONTEXT, "seed": 3}),
    ],
)
def test_two_idempotency_keys_are_422_naming_the_header(shared_client, path, body):
    totals = (shared_client.get("/v1/experiences", params={"limit": 1}).json()["total"], shared_client.get("/v1/models").json()["total"])
    headers = [("content-type", "application/json"), ("Idempotency-Key", "key-a"), ("Idempotency-Key", "key-b")]
    r = shared_client.post(path, content=json.dumps(body), headers=headers)
    assert r.status_code == 422, r.text
    assert r.json()["detail"] == {"field": "Idempotency-Key", "message": "given 2 times; send one key per request", "code": "invalid"}
    assert (
        shared_client.get("/v1/experiences", params={"limit": 1}).json()["total"],
        shared_client.get("/v1/models").json()["total"],
    ) == totals
    # neither key was taken: each one alone still does the work once
    assert shared_client.post(path, content=json.dumps(body), headers=headers[:2]).status_code in (200, 201)


@pytest.mark.parametrize("key, value", [("time", [1]), ("model_id", [1]), ("object", 5), ("robot_id", ["r"])])
def test_a_wrong_type_in_a_union_field_names_the_field_not_the_member(shared_client, key, value):
    r = shared_client.post("/v1/experiences", json={"experiences": [dict(GRASP, **{key: value})]})
    assert r.status_code == 422, r.text
    assert {e["field"] for e in r.json()["detail"].get("errors") or [r.json()["detail"]]} == {f"experiences[0].{key}"}
