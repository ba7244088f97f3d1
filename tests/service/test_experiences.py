"""POST/GET /v1/experiences: atomic batches, field-naming errors, filters, body limits."""

from __future__ import annotations

import copy
import json

from .conftest import make_client, make_settings


def test_posted_experiences_get_ids_and_are_listed(client, drawer_records):
    r = client.post("/v1/experiences", json={"experiences": drawer_records[:5]})
    assert r.status_code == 201
    ids = r.json()["ids"]
    assert len(ids) == 5 and ids == sorted(ids)
    body = client.get("/v1/experiences", params={"action": "grasp_handle", "limit": 1000}).json()
    assert body["total"] == 100 + 5
    listed = {e["id"]: e for e in body["experiences"]}
    assert listed[ids[0]]["parameters"] == drawer_records[0]["parameters"]


def test_listing_filters_by_object_and_pages(client):
    page = client.get("/v1/experiences", params={"object": "cup", "limit": 10, "offset": 5}).json()
    assert page["total"] == 50
    assert len(page["experiences"]) == 10
    assert all(e["object"] == "cup" for e in page["experiences"])


def test_a_batch_with_one_bad_record_stores_nothing(client, drawer_records):
    recs = copy.deepcopy(drawer_records[:3])
    recs[2]["context"]["handle_min"] = [0.1, 0.2]
    r = client.post("/v1/experiences", json={"experiences": recs})
    assert r.status_code == 422
    assert r.json()["detail"]["field"] == "experiences[2].context.handle_min"
    assert client.get("/v1/experiences", params={"action": "grasp_handle"}).json()["total"] == 100


def test_the_field_index_counts_across_actions(client, drawer_records, pull_records):
    recs = [pull_records[0], drawer_records[0], copy.deepcopy(drawer_records[1])]
    recs[2]["parameters"] = {"dx": 0.0, "dy": 0.0}
    r = client.post("/v1/experiences", json={"experiences": recs})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "experiences[2].parameters"


def test_nan_and_infinity_are_rejected_with_the_field(client, drawer_records):
    rec = copy.deepcopy(drawer_records[0])
    text = json.dumps({"experiences": [rec]}).replace(str(rec["parameters"]["dy"]), "NaN", 1)
    r = client.post("/v1/experiences", content=text, headers={"content-type": "application/json"})
    assert r.status_code == 422
    assert r.json()["detail"]["field"] == "experiences[0].parameters.dy"
    text = json.dumps({"experiences": [rec]}).replace(str(rec["parameters"]["dy"]), "1e999", 1)
    assert client.post("/v1/experiences", content=text, headers={"content-type": "application/json"}).status_code == 422


def test_an_unknown_action_is_422(client, drawer_records):
    rec = dict(drawer_records[0], action="juggle")
    r = client.post("/v1/experiences", json={"experiences": [rec]})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "experiences[0].action"


def test_success_must_be_a_boolean(client, drawer_records):
    rec = dict(drawer_records[0], success="yes")
    r = client.post("/v1/experiences", json={"experiences": [rec]})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "experiences[0].success"


def test_unknown_record_fields_are_422(client, drawer_records):
    rec = dict(drawer_records[0], colour="red")
    assert client.post("/v1/experiences", json={"experiences": [rec]}).status_code == 422


def test_malformed_json_is_422_json(client):
    r = client.post("/v1/experiences", content=b'{"experiences": [', headers={"content-type": "application/json"})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "body"


def test_an_empty_batch_is_422(client):
    assert client.post("/v1/experiences", json={"experiences": []}).status_code == 422


def test_a_body_over_the_limit_is_413(tmp_path, drawer_records):
    with make_client(make_settings(tmp_path, max_body_bytes=2000)) as c:
        r = c.post("/v1/experiences", json={"experiences": drawer_records[:20]})
        assert r.status_code == 413 and r.json()["detail"]["code"] == "too_large"

        def chunks():
            yield b'{"experiences": ['
            for _ in range(100):
                yield b" " * 100

        r = c.post("/v1/experiences", content=chunks(), headers={"content-type": "application/json"})
        assert r.status_code == 413


def test_bad_query_parameters_are_422(client):
    r = client.get("/v1/experiences", params={"limit": 0})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "limit"
