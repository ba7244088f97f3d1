"""User-defined actions through the REST API: origin "user" from $EXECPLAIN_ACTIONS_PATH,
replacement at run time (models keep the spec they were learned with), learning settings, and a
spec with definitions out of order learned, written and reloaded."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest

from execplain.reasoning.model import ExecutionModel, learn_model
from execplain.rules.spec import load_action
from execplain.service.cli import main

from .conftest import make_client, make_settings

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "examples" / "place_object"
CTX = {"region_min": [0.42, -0.08], "region_max": [0.58, 0.08]}


@pytest.fixture(scope="module")
def place_records() -> list[dict]:
    out = subprocess.run(
        [sys.executable, str(EXAMPLE / "generate.py"), "--n", "120", "--seed", "4"], check=True, capture_output=True, text=True
    ).stdout
    return [json.loads(line) for line in out.splitlines()]


@pytest.fixture
def user_client(tmp_path, monkeypatch):
    monkeypatch.setenv("EXECPLAIN_ACTIONS_PATH", str(EXAMPLE))
    with make_client(make_settings(tmp_path)) as c:
        yield c


def _spec() -> dict:
    return json.loads((EXAMPLE / "place_object.json").read_text())


def test_a_spec_from_the_actions_path_is_origin_user(user_client):
    names = {a["name"]: a["origin"] for a in user_client.get("/v1/actions").json()["actions"]}
    assert names["place_object"] == "user" and names["grasp_handle"] == "shipped"
    assert user_client.get("/v1/actions/place_object").json()["origin"] == "user"


def test_a_broken_user_spec_file_is_reported_and_the_others_still_listed(tmp_path, monkeypatch):
    folder = tmp_path / "specs"
    folder.mkdir()
    (folder / "place_object.json").write_text((EXAMPLE / "place_object.json").read_text())
    broken = _spec()
    broken["name"] = "broken_place"
    broken["relations"][0]["parameters"] = ["dq"]
    (folder / "broken_place.json").write_text(json.dumps(broken))
    (folder / "not_json.json").write_text("{")
    monkeypatch.setenv("EXECPLAIN_ACTIONS_PATH", str(folder))
    with make_client(make_settings(tmp_path)) as c:
        r = c.get("/v1/actions")
        assert r.status_code == 200, r.text
        listed = {a["name"] for a in r.json()["actions"]}
        assert {"place_object", "grasp_handle", "pull"} <= listed and not {"broken_place", "not_json"} & listed
        invalid = {i["name"]: i for i in r.json()["invalid"]}
        assert set(invalid) == {"broken_place", "not_json"}
        assert "dq" in invalid["broken_place"]["message"] and "broken_place.json" in invalid["broken_place"]["field"]
        assert "invalid JSON" in invalid["not_json"]["message"]
        one = c.get("/v1/actions/broken_place")  # using it still names the problem
        assert one.status_code == 422 and "dq" in one.json()["detail"]["message"]


def test_a_user_spec_is_replaced_at_run_time_and_old_models_keep_theirs(user_client, place_records):
    assert user_client.post("/v1/experiences", json={"experiences": place_records}).status_code == 201
    first = user_client.post("/v1/models", json={"action": "place_object"})
    assert first.status_code == 201, first.text
    stricter = _spec()
    stricter["relations"][1]["threshold"] = 0.03  # inside_y: 3 cm instead of 2
    r = user_client.put("/v1/actions/place_object", json=stricter)
    assert r.status_code == 201 and r.json()["origin"] == "registered"  # stored: it now shadows the file
    assert user_client.get("/v1/actions/place_object").json()["spec"]["relations"][1]["threshold"] == 0.03
    stricter["relations"][1]["threshold"] = 0.04
    assert user_client.put("/v1/actions/place_object", json=stricter).status_code == 200  # replaced again
    second = user_client.post("/v1/models", json={"action": "place_object"}).json()
    old = user_client.get(f"/v1/models/{first.json()['id']}/document").json()
    new = user_client.get(f"/v1/models/{second['id']}/document").json()
    assert old["spec"]["relations"][1]["threshold"] == 0.02 and new["spec"]["relations"][1]["threshold"] == 0.04
    # each model grounds with its own spec: dy = -0.055 leaves 2.5 cm, enough for 2 cm, not for 4 cm
    from execplain.rules.experiences import parse_context, parse_parameters

    def inside_y(document):
        model = ExecutionModel.from_json(document)
        g = model.ground(parse_context(model.spec, CTX), parse_parameters(model.spec, {"dx": 0.0, "dy": -0.055})[None, :])
        return bool(g.states[0, model.spec.relation_index("inside_y")])

    assert inside_y(old) and not inside_y(new)


def test_registering_a_user_name_by_post_replaces_the_file(user_client):
    r = user_client.post("/v1/actions", json=_spec())
    assert r.status_code == 201 and r.json()["origin"] == "registered"
    again = user_client.post("/v1/actions", json=_spec())
    assert again.status_code == 409 and "PUT /v1/actions/place_object" in again.json()["detail"]["message"]


def test_put_refuses_a_shipped_action_and_a_name_mismatch(user_client):
    shipped = json.loads((ROOT / "rules" / "specs" / "pull.json").read_text())
    assert user_client.put("/v1/actions/pull", json=shipped).status_code == 409
    r = user_client.put("/v1/actions/other_name", json=_spec())
    assert r.status_code == 422 and r.json()["detail"]["field"] == "name"


def test_put_with_a_bad_spec_names_the_entry(user_client):
    bad = _spec()
    bad["relations"][3]["parameters"] = ["dy", "dz"]
    r = user_client.put("/v1/actions/place_object", json=bad)
    assert r.status_code == 422
    assert r.json()["detail"]["field"] == "relations[3].parameters[1]" and "unknown parameter 'dz'" in r.json()["detail"]["message"]


def test_learning_settings_reach_the_model(user_client, place_records):
    assert user_client.post("/v1/experiences", json={"experiences": place_records}).status_code == 201
    r = user_client.post("/v1/models", json={"action": "place_object", "noise": 0.05, "seed": 7, "entropy_threshold": 0.2})
    assert r.status_code == 201, r.text
    doc = user_client.get(f"/v1/models/{r.json()['id']}/document").json()
    assert doc["success_model"]["noise"] == pytest.approx(0.05) and doc["entropy_threshold"] == 0.2

    same = learn_model(load_action("place_object"), place_records, entropy_threshold=0.2, noise=0.05, random_state=7)
    assert doc["success_model"] == json.loads(json.dumps(same.to_json()["success_model"]))  # seed is the GP fit's random_state
    for bad in ({"noise": 0}, {"noise": "0.1"}, {"seed": -1}, {"seed": 1.5}):
        r = user_client.post("/v1/models", json={"action": "place_object", **bad})
        assert r.status_code == 422, bad


def test_out_of_order_definitions_learn_write_and_reload_through_the_api_and_the_cli(tmp_path, place_records, capsys):
    spec = _spec()
    spec["name"] = "place_reordered"
    spec["definitions"] = dict(reversed(list(spec["definitions"].items())))  # every definition before what it reads
    records = [dict(copy.deepcopy(r), action="place_reordered") for r in place_records]
    with make_client(make_settings(tmp_path)) as c:
        assert c.post("/v1/actions", json=spec).status_code == 201
        assert c.post("/v1/experiences", json={"experiences": records}).status_code == 201
        model_id = c.post("/v1/models", json={"action": "place_reordered"}).json()["id"]
        doc = c.get(f"/v1/models/{model_id}/document").json()
        api_rules = c.get(f"/v1/models/{model_id}/rules").text
    path = tmp_path / "model.json"
    path.write_text(json.dumps(doc, sort_keys=True))  # as the CLI writes: definitions reordered again
    assert ExecutionModel.from_json(json.loads(path.read_text())).program == api_rules
    assert main(["rules", str(path)]) == 0 and capsys.readouterr().out == api_rules
    assert main(["explain", str(path), "--context", json.dumps(CTX), "--parameters", '{"dx": 0.0, "dy": -0.09}']) == 0
    assert "verified by clingo" in capsys.readouterr().out


def test_an_action_named_by_an_asp_keyword_is_refused_at_registration(user_client):
    spec = dict(_spec(), name="not")
    r = user_client.post("/v1/actions", json=spec)
    assert r.status_code == 422, r.text
    assert r.json()["detail"]["field"].endswith("name") and "ASP keyword" in r.json()["detail"]["message"]
    assert "not" not in {a["name"] for a in user_client.get("/v1/actions").json()["actions"]}
