"""Numbers over REST are checked as numbers whatever their JSON spelling: an integer beyond 64 bits
(a float's range or not) in any field is 422 naming the field and stores nothing; a path id of
thousands of digits is 422 naming model_id; parameters outside the spec's bounds are never stored;
learning never stores a model that cannot be used; integers round-trip exactly."""

from __future__ import annotations

import copy
import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from execplain.rules.spec import load_action
from execplain.service.store import crud
from execplain.service.store.idempotency import fingerprint
from tests.synthetic import pull_experiences

from .conftest import DRAWER_CONTEXT, GOOD_GRASP, make_client, make_settings, seeded_model_id

# integer literals as JSON digits: just past 64 bits up to beyond a float, and past Python's 4,300-digit int-from-text limit
BIG = st.one_of(
    st.integers(2**63, 10**400).map(str),
    st.integers(-(10**400), -(2**63) - 1).map(str),
    st.integers(4300, 6000).map(lambda n: "1" + "0" * n),
)
EXPERIENCE = {"action": "grasp_handle", "object": "drawer_handle", "context": DRAWER_CONTEXT, "parameters": GOOD_GRASP, "success": True}


def _post(client, path, body, **kwargs):
    """POST ``body`` where the string "BIG" stands for the integer literal ``big`` (JSON digits)."""
    big = kwargs.pop("big", None)
    raw = json.dumps(body)
    if big is not None:
        raw = raw.replace('"BIG"', big)
    return client.post(path, content=raw, headers={"content-type": "application/json", **kwargs.get("headers", {})})


def _with_big(doc, path):
    out = copy.deepcopy(doc)
    target = out
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = "BIG"
    return out


def _total(client):
    return client.get("/v1/experiences", params={"limit": 1}).json()["total"]


def _check_refused(client, path, body, where, field, big):
    before = _total(client)
    r = _post(client, path, _with_big(body, where), big=big)
    assert r.status_code == 422, (path, r.status_code, r.text[:200])
    assert r.json()["detail"]["field"] == field and "64-bit" in r.json()["detail"]["message"]
    assert _total(client) == before


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    big=BIG,
    case=st.sampled_from(
        [
            ("experiences", ("experiences", 0, "parameters", "dx"), "experiences[0].parameters.dx"),
            ("experiences", ("experiences", 0, "context", "handle_min", 1), "experiences[0].context.handle_min[1]"),
            ("experiences", ("experiences", 0, "seed"), "experiences[0].seed"),
            ("experiences", ("experiences", 0, "model_id"), "experiences[0].model_id"),
            ("explain", ("parameters", "dz"), "parameters.dz"),
            ("predict", ("parameters", 0, "dy"), "parameters[0].dy"),
            ("diagnose", ("parameters", "dx"), "parameters.dx"),
            ("sample", ("count",), "count"),
            ("sample", ("context", "handle_max", 0), "context.handle_max[0]"),
            ("suggest", ("context", "handle_min", 2), "context.handle_min[2]"),
            ("sim", ("parameters", "duration"), "parameters.duration"),
            ("models", ("seed",), "seed"),
        ]
    ),
)
def test_an_integer_beyond_64_bits_in_any_numeric_field_is_422_naming_it_and_stores_nothing(shared_client, big, case):
    route, where, field = case
    mid = seeded_model_id(shared_client, "drawer_handle")
    paths = {"experiences": "/v1/experiences", "models": "/v1/models", "sim": "/v1/sim/execute"}
    bodies = {
        "experiences": {"experiences": [EXPERIENCE]},
        "explain": {"context": DRAWER_CONTEXT, "parameters": GOOD_GRASP},
        "predict": {"context": DRAWER_CONTEXT, "parameters": [GOOD_GRASP]},
        "diagnose": {"context": DRAWER_CONTEXT, "parameters": GOOD_GRASP},
        "sample": {"context": DRAWER_CONTEXT, "count": 1},
        "suggest": {"context": DRAWER_CONTEXT},
        "sim": {"scenario": "pull_cup", "parameters": {"duration": 1.0}, "seed": 1},
        "models": {"action": "pull", "seed": 1},
    }
    _check_refused(shared_client, paths.get(route, f"/v1/models/{mid}/{route}"), bodies[route], where, field, big)


def test_the_largest_and_smallest_64_bit_seeds_round_trip_exactly(shared_client):
    for seed in (2**63 - 1, -(2**63), 2**53 + 1):
        r = shared_client.post("/v1/experiences", json={"experiences": [dict(EXPERIENCE, seed=seed)]})
        assert r.status_code == 201, r.text
        stored = shared_client.get("/v1/experiences", params={"limit": 1, "offset": _total(shared_client) - 1}).json()["experiences"][0]
        assert stored["id"] == r.json()["ids"][0] and stored["seed"] == seed and type(stored["seed"]) is int


def test_the_same_idempotency_key_with_seeds_past_64_bits_is_never_a_replay(shared_client):
    headers = {"Idempotency-Key": "seed-beyond-64-bits"}
    body = {"experiences": [dict(EXPERIENCE, seed="BIG")]}
    first = _post(shared_client, "/v1/experiences", body, big=str(2**70), headers=headers)
    second = _post(shared_client, "/v1/experiences", body, big=str(2**70 + 1), headers=headers)
    for r in (first, second):
        assert r.status_code == 422 and r.json()["detail"]["field"] == "experiences[0].seed"
        assert "idempotent-replayed" not in r.headers


def test_fingerprints_tell_integers_past_64_bits_apart_and_keep_key_order_free():
    assert fingerprint(b"", b'{"seed": %d}' % 2**70) != fingerprint(b"", b'{"seed": %d}' % (2**70 + 1))
    assert fingerprint(b"", b'{"a": %d, "b": 1}' % 2**70) == fingerprint(b"", b'{"b":1,"a":%d}' % 2**70)
    assert fingerprint(b"", b'{"a": 1, "b": 2}') == fingerprint(b"", b'{"b": 2, "a": 1}')


def test_a_path_id_of_thousands_of_digits_is_422_naming_model_id(short_and_plain_apps):
    body = {"context": DRAWER_CONTEXT, "parameters": GOOD_GRASP}
    for client in short_and_plain_apps:
        for digits in (20, 4301, 5000):
            mid = "9" * digits
            for verb, b in (
                ("sample", {"context": DRAWER_CONTEXT}),
                ("explain", body),
                ("predict", dict(body, parameters=[GOOD_GRASP])),
                ("diagnose", body),
                ("suggest", {"context": DRAWER_CONTEXT}),
            ):
                r = client.post(f"/v1/models/{mid}/{verb}", json=b)
                assert r.status_code == 422 and r.json()["detail"]["field"] == "model_id", (verb, digits, r.status_code)
            assert client.get(f"/v1/models/{mid}").status_code == 422


def test_a_long_path_id_on_a_keyed_server_answers_as_a_bad_id_does(tmp_path):
    with make_client(make_settings(tmp_path, api_key="k" * 32)) as keyed:
        body = {"context": DRAWER_CONTEXT}
        zero = keyed.post("/v1/models/0/sample", json=body)
        long_ = keyed.post(f"/v1/models/{'9' * 5000}/sample", json=body)
        assert long_.status_code == zero.status_code and long_.json()["detail"]["field"] == zero.json()["detail"]["field"]


def test_a_parameter_outside_the_spec_bounds_is_refused_naming_the_bounds_and_stores_nothing(shared_client):
    before = _total(shared_client)
    bad = dict(EXPERIENCE, parameters=dict(GOOD_GRASP, dx=1e200))
    r = shared_client.post("/v1/experiences", json={"experiences": [EXPERIENCE, bad]})
    assert r.status_code == 422
    detail = r.json()["detail"]
    assert detail["field"] == "experiences[1].parameters.dx" and "[-0.4, 0.4]" in detail["message"]
    assert _total(shared_client) == before


def test_a_context_value_beyond_a_million_is_refused(shared_client):
    ctx = {"handle_min": [0.71, -0.21, 0.58], "handle_max": [2e6, 0.18, 0.69]}
    r = shared_client.post("/v1/experiences", json={"experiences": [dict(EXPERIENCE, context=ctx)]})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "experiences[0].context.handle_max[0]"


def test_a_noise_below_the_floor_is_422_naming_noise_and_stores_no_model(shared_client):
    before = shared_client.get("/v1/models", params={"limit": 1}).json()["total"]
    for noise in (1e-300, 1.4e-45, 5e-11):
        r = shared_client.post("/v1/models", json={"action": "pull", "noise": noise})
        assert r.status_code == 422 and r.json()["detail"]["field"] == "noise", r.text
    assert shared_client.post("/v1/models", json={"action": "pull", "noise": 1e-10}).status_code == 201
    assert shared_client.get("/v1/models", params={"limit": 1}).json()["total"] == before + 1


def test_a_spec_expression_literal_beyond_a_float_is_422_naming_the_entry(shared_client):
    spec = json.loads(json.dumps(load_action("grasp_handle").source))
    spec["name"] = "grasp_long_literal"
    spec["definitions"]["px"] = "bx + dx * 1" + "0" * 400
    r = shared_client.post("/v1/actions", json=spec)
    assert r.status_code == 422 and r.json()["detail"]["field"] == "definitions.px", r.text


def _wide_pull(name: str, mode: bool) -> dict:
    spec = json.loads(json.dumps(load_action("pull").source))
    spec["name"] = name
    if mode:  # 1,000 mode values; experiences reach only the last two (indices 998 and 999)
        spec["mode"]["cuts"] = [float(i) for i in range(-998, 0)] + [0.15]
        spec["mode"]["values"] = [f"unreached{i}" for i in range(998)] + ["short", "long"]
    else:  # an ordinal duration of 200 values, most experiences past value 127
        rel = next(r for r in spec["relations"] if r["name"] == "duration")
        rel["cuts"] = [round(0.005 * i, 3) for i in range(1, 200)]
        rel["values"] = [f"d{i}" for i in range(200)]
        rel.pop("text", None)
    return spec


def test_learning_a_wide_mode_or_ordinal_relation_is_refused_at_registration_or_gives_a_usable_model(shared_client):
    records = pull_experiences(120, seed=22)
    for name, mode in (("pull_wide_mode", True), ("pull_wide_ordinal", False)):
        r = shared_client.post("/v1/actions", json=_wide_pull(name, mode))
        if r.status_code == 422:  # a spec size limit: refused before anything is learned
            continue
        assert r.status_code == 201, r.text
        assert shared_client.post("/v1/experiences", json={"experiences": [dict(x, action=name) for x in records]}).status_code == 201
        learned = shared_client.post("/v1/models", json={"action": name})
        assert learned.status_code == 201, learned.text
        mid = learned.json()["id"]
        for x in records[:5]:
            r = shared_client.post(f"/v1/models/{mid}/explain", json={"context": x["context"], "parameters": x["parameters"]})
            assert r.status_code == 200, r.text


def test_learning_over_an_experience_stored_before_the_bounds_check_names_it_and_stores_no_model(client):
    services = client.app.state.services
    bad = dict(EXPERIENCE, parameters=dict(GOOD_GRASP, dx=1e200))
    with services.db.write() as session:  # as an older version stored it, unchecked
        (bad_id,) = crud.add_experiences(session, [bad])
    before = client.get("/v1/models", params={"limit": 1}).json()["total"]
    r = client.post("/v1/models", json={"action": "grasp_handle", "object": "drawer_handle"})
    assert r.status_code == 409, r.text
    detail = r.json()["detail"]
    assert detail["field"] == "object" and f"stored experience {bad_id}.parameters.dx" in detail["message"]
    assert client.get("/v1/models", params={"limit": 1}).json()["total"] == before
