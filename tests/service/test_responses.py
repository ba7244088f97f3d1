"""Typed responses: every answer of sample, why, explain, diagnose and predict is exactly its
response model (nothing missing, nothing extra), and /openapi.json documents the literal fields."""

from __future__ import annotations

import json

from execplain.reasoning import ExecutionModel, diagnose, explain
from execplain.service.app import openapi_document
from execplain.service.cli import main
from execplain.service.schemas import DiagnosisPublic, ExplanationPublic, PredictResponse, SampleResponse, SampleWhy

from .conftest import BAD_GRASP, DRAWER_CONTEXT, GOOD_GRASP, make_settings, seeded_model_id

PULL_CONTEXT = {"object_position": [0.75, 0.0, 0.78], "goal_position": [0.45, 0.0, 0.78], "edge_distance": 0.6}


def exactly(model, doc):
    """The document read as the model and written back is the same document."""
    assert model.model_validate(doc).model_dump(mode="json") == doc
    return doc


def test_sample_and_why_answers_are_their_models(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    body = None
    for seed in range(30):
        body = shared_client.post(
            f"/v1/models/{mid}/sample", json={"context": DRAWER_CONTEXT, "count": 5, "seed": seed, "include_rejected": True}
        ).json()
        if body["rejected"]:
            break
    assert body and body["rejected"] and body["rejected"][0]["reasons"]
    exactly(SampleResponse, body)
    for sid in (body["samples"][0]["id"], body["rejected"][0]["id"]):
        exactly(SampleWhy, shared_client.get(f"/v1/samples/{sid}/why").json())
    r_minus = shared_client.post(
        f"/v1/models/{mid}/sample", json={"context": DRAWER_CONTEXT, "count": 2, "seed": 1, "method": "r_minus"}
    ).json()
    assert exactly(SampleResponse, r_minus)["samples"][0]["explanation"] is None


def test_explain_answers_are_their_model(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    for params in (GOOD_GRASP, BAD_GRASP):
        doc = shared_client.post(f"/v1/models/{mid}/explain", json={"context": DRAWER_CONTEXT, "parameters": params}).json()
        exactly(ExplanationPublic, doc)
    assert doc["violated"] and isinstance(doc["violated"][0]["expected"], bool) and doc["counterfactual"]["verified"]
    pull = seeded_model_id(shared_client, "cup")
    doc = exactly(
        ExplanationPublic,
        shared_client.post(f"/v1/models/{pull}/explain", json={"context": PULL_CONTEXT, "parameters": {"duration": 0.5}}).json(),
    )
    assert doc["mode_quantity"]["unit"] == "m" and any(isinstance(l["expected"], str) for l in doc["literals"])


def test_diagnose_and_predict_answers_are_their_models(shared_client):
    mid = seeded_model_id(shared_client, "drawer_handle")
    methods = set()
    for params in (BAD_GRASP, GOOD_GRASP):
        doc = shared_client.post(
            f"/v1/models/{mid}/diagnose", json={"context": DRAWER_CONTEXT, "parameters": params, "outcome": {"severity": "failure"}}
        ).json()
        methods.add(exactly(DiagnosisPublic, doc)["method"])
    assert methods == {"violation", "falsification"}
    doc = shared_client.post(f"/v1/models/{mid}/predict", json={"context": DRAWER_CONTEXT, "parameters": [GOOD_GRASP, BAD_GRASP]}).json()
    exactly(PredictResponse, doc)


def test_openapi_documents_every_literal_field(shared_client):
    spec = shared_client.get("/openapi.json").json()
    schemas = spec["components"]["schemas"]

    def response_schema(path):
        return spec["paths"][path]["post"]["responses"]["200"]["content"]["application/json"]["schema"]["$ref"].rsplit("/", 1)[1]

    assert response_schema("/v1/models/{model_id}/explain") == "ExplanationPublic"
    assert response_schema("/v1/models/{model_id}/diagnose") == "DiagnosisPublic"
    literal = schemas["LiteralExplanationPublic"]["properties"]
    assert {"relation", "expected", "actual", "holds", "quantity", "margin", "text"} <= set(literal)
    assert {t["type"] for t in literal["expected"]["anyOf"]} == {"boolean", "string"}
    assert set(schemas["ViolationAtom"]["properties"]) == {"relation", "expected", "actual", "atom"}
    assert set(schemas["ConditionPublic"]["properties"]) == {"relation", "value"}
    assert "$ref" in str(schemas["SamplePublic"]["properties"]["explanation"]) and "$ref" in str(
        schemas["SampleWhy"]["properties"]["explanation"]
    )


def test_cli_python_and_rest_write_the_same_json(shared_client, tmp_path, capsys):
    mid = seeded_model_id(shared_client, "drawer_handle")
    doc = shared_client.get(f"/v1/models/{mid}/document").json()
    model = ExecutionModel.from_json(doc)
    path = tmp_path / "m.json"
    model.save(path)
    args = ["--context", json.dumps(DRAWER_CONTEXT), "--parameters", json.dumps(BAD_GRASP), "--json"]
    rest = shared_client.post(f"/v1/models/{mid}/explain", json={"context": DRAWER_CONTEXT, "parameters": BAD_GRASP}).json()
    assert main(["explain", str(path), *args]) == 0
    assert rest == explain(model, DRAWER_CONTEXT, BAD_GRASP).to_json() == json.loads(capsys.readouterr().out)
    rest = shared_client.post(f"/v1/models/{mid}/diagnose", json={"context": DRAWER_CONTEXT, "parameters": BAD_GRASP}).json()
    assert main(["diagnose", str(path), *args]) == 0
    cli, python = json.loads(capsys.readouterr().out), diagnose(model, DRAWER_CONTEXT, BAD_GRASP).to_json()
    assert rest.pop("seconds") >= 0 and cli.pop("seconds") >= 0 and python.pop("seconds") >= 0
    assert rest == python == cli
    assert main(["check", str(path), *args[:-1]]) == 0
    violated = json.loads(capsys.readouterr().out)["violated"]
    assert violated == [
        {k: v[k] for k in ("relation", "expected", "actual")} for v in explain(model, DRAWER_CONTEXT, BAD_GRASP).to_json()["violated"]
    ]


def test_the_document_built_without_a_store_is_the_served_one(shared_client, tmp_path):
    """openapi_document() (what schema-driven tests and client generators read) equals /openapi.json,
    and building it opens no database."""
    doc = openapi_document(make_settings(tmp_path))
    assert doc == shared_client.get("/openapi.json").json()
    assert list(tmp_path.iterdir()) == []
