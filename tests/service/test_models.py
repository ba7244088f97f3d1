"""POST/GET /v1/models: learning versions, reading, rules and exports."""

from __future__ import annotations

import threading

from execplain.reasoning.model import ExecutionModel

from .conftest import seeded_model_id


def _post(client, records):
    assert client.post("/v1/experiences", json={"experiences": records}).status_code == 201


def test_learning_creates_a_version_with_preconditions(client, drawer_records):
    r = client.post("/v1/models", json={"action": "grasp_handle", "object": "drawer_handle"})
    assert r.status_code == 201, r.text
    body = r.json()
    assert body["version"] == 2  # the seeded model is version 1
    assert body["n_experiences"] == 50 and len(body["experience_ids"]) == 50
    relations = {p["relation"]: p["value"] for p in body["modes"]["default"]["preconditions"]}
    assert relations["in_front_of_x"] is True
    assert "created_at" in body


def test_a_new_learn_never_overwrites_an_old_version(client, drawer_records):
    old = client.get("/v1/models/1").json()
    _post(client, drawer_records)
    new = client.post("/v1/models", json={"action": "grasp_handle", "object": "drawer_handle"}).json()
    assert new["version"] == 2 and new["n_experiences"] == 50 + len(drawer_records)
    assert client.get("/v1/models/1").json() == old


def test_versions_are_unique_under_concurrent_learns(client):
    codes, versions = [], []

    def learn():
        r = client.post("/v1/models", json={"action": "pull", "object": "cup"})
        codes.append(r.status_code)
        versions.append(r.json().get("version"))

    threads = [threading.Thread(target=learn) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert codes == [201] * 4
    assert sorted(versions) == [2, 3, 4, 5]


def test_learning_without_experiences_is_409(client):
    r = client.post("/v1/models", json={"action": "grasp_handle", "object": "wardrobe_handle"})
    assert r.status_code == 409 and r.json()["detail"]["code"] == "conflict"


def test_learning_from_failures_only_is_409(client, drawer_records):
    failures = [dict(r, object="bin_handle") for r in drawer_records if not r["success"]]
    _post(client, failures)
    assert client.post("/v1/models", json={"action": "grasp_handle", "object": "bin_handle"}).status_code == 409


def test_learning_an_unknown_action_is_422(client):
    r = client.post("/v1/models", json={"action": "juggle"})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "action"


def test_entropy_threshold_is_checked(client):
    r = client.post("/v1/models", json={"action": "pull", "entropy_threshold": -1})
    assert r.status_code == 422 and r.json()["detail"]["field"] == "entropy_threshold"


def test_models_are_listed_and_filtered(shared_client):
    body = shared_client.get("/v1/models").json()
    assert body["total"] == 3
    assert {m["object"] for m in body["models"]} == {"drawer_handle", "fridge_handle", "cup"}
    assert shared_client.get("/v1/models", params={"action": "pull"}).json()["total"] == 1


def test_an_unknown_model_is_404(shared_client):
    for path in ("/v1/models/999", "/v1/models/999/rules", "/v1/models/999/export"):
        r = shared_client.get(path)
        assert r.status_code == 404 and r.json()["detail"]["code"] == "not_found"


def test_rules_are_the_asp_program(shared_client):
    text = shared_client.get(f"/v1/models/{seeded_model_id(shared_client, 'drawer_handle')}/rules").text
    assert "pre(" in text and "violated" in text


def test_exports_in_every_format(shared_client):
    mid = seeded_model_id(shared_client, "cup")
    assert "(define" in shared_client.get(f"/v1/models/{mid}/export", params={"format": "pddl"}).text
    assert "pre(" in shared_client.get(f"/v1/models/{mid}/export", params={"format": "asp"}).text
    assert shared_client.get(f"/v1/models/{mid}/export", params={"format": "text"}).text.strip()
    assert shared_client.get(f"/v1/models/{mid}/export", params={"format": "docx"}).status_code == 422


def test_the_model_document_round_trips(shared_client):
    doc = shared_client.get("/v1/models/1/document").json()
    assert ExecutionModel.from_json(doc).spec.name == doc["action"]


def test_ids_out_of_range_are_422_not_500(shared_client):
    assert shared_client.get(f"/v1/models/{2**70}").status_code == 422
    assert shared_client.get("/v1/models/0").status_code == 422


def test_timestamps_keep_their_timezone_after_a_round_trip(shared_client):
    listed = shared_client.get("/v1/models").json()["models"][0]["created_at"]
    one = shared_client.get("/v1/models/1").json()["created_at"]
    assert listed == one and (one.endswith("Z") or one.endswith("+00:00"))
