"""The API key: writes need it when configured, reads stay open unless asked; CORS off by default."""

from __future__ import annotations

import json

import pytest

from .conftest import make_client, make_settings

KEY = "s3cret-key"


@pytest.fixture
def keyed(tmp_path):
    with make_client(make_settings(tmp_path, api_key=KEY)) as c:
        yield c


def test_writes_without_the_key_are_401(keyed):
    r = keyed.post("/v1/models", json={"action": "pull", "object": "cup"})
    assert r.status_code == 401 and r.json()["detail"]["code"] == "unauthorized"


def test_a_wrong_key_is_401(keyed):
    r = keyed.post("/v1/models", json={"action": "pull", "object": "cup"}, headers={"X-API-Key": "nope"})
    assert r.status_code == 401


def test_the_key_in_a_header_or_as_bearer_allows_writes(keyed):
    assert keyed.post("/v1/models", json={"action": "pull", "object": "cup"}, headers={"X-API-Key": KEY}).status_code == 201
    assert keyed.post("/v1/models", json={"action": "pull", "object": "cup"}, headers={"Authorization": f"Bearer {KEY}"}).status_code == 201


def test_reads_stay_open(keyed):
    assert keyed.get("/v1/models").status_code == 200
    assert (
        keyed.post(
            "/v1/models/1/predict",
            json={"context": {"handle_min": [0.7, 0, 0.5], "handle_max": [0.8, 0.1, 0.6]}, "parameters": [{"dx": 0, "dy": 0, "dz": 0}]},
        ).status_code
        == 200
    )


def test_reads_can_require_the_key(tmp_path):
    with make_client(make_settings(tmp_path, api_key=KEY, read_key_required=True)) as c:
        assert c.get("/v1/models").status_code == 401
        assert c.get("/v1/models", headers={"X-API-Key": KEY}).status_code == 200
        assert c.get("/health").status_code == 200


def test_the_key_never_reaches_the_log(tmp_path, caplog):
    with make_client(make_settings(tmp_path, api_key=KEY)) as c, caplog.at_level("INFO", logger="execplain"):
        c.post("/v1/models", json={"action": "pull"}, headers={"X-API-Key": KEY})
        c.post("/v1/models", json={"action": "pull"}, headers={"X-API-Key": KEY + "x"})
    assert caplog.records and KEY not in caplog.text


def test_one_access_line_per_request_with_latency(client, caplog):
    with caplog.at_level("INFO", logger="execplain.access"):
        client.get("/health")
    lines = [json.loads(r.getMessage()) for r in caplog.records if r.name == "execplain.access"]
    assert len(lines) == 1 and lines[0]["path"] == "/health" and lines[0]["ms"] >= 0


def test_cors_is_off_by_default(client):
    r = client.options("/v1/models", headers={"Origin": "http://evil.example", "Access-Control-Request-Method": "GET"})
    assert "access-control-allow-origin" not in r.headers


def test_sampling_is_a_write_and_needs_the_key(keyed):
    body = {"context": {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}, "seed": 1}
    assert keyed.post("/v1/models/1/sample", json=body).status_code == 401
    assert keyed.post("/v1/models/1/sample", json=body, headers={"X-API-Key": KEY}).status_code == 200
    assert keyed.get("/openapi.json").json()["paths"]["/v1/models/{model_id}/sample"]["post"]["security"]


def test_the_key_check_accepts_the_key_and_refuses_a_wrong_or_missing_one(keyed):
    for headers in ({"X-API-Key": KEY}, {"Authorization": f"Bearer {KEY}"}):
        r = keyed.get("/v1/auth/check", headers=headers)
        assert r.status_code == 200 and r.json() == {"status": "ok", "key_required": True}
    for headers in ({}, {"X-API-Key": KEY + "x"}, {"X-API-Key": ""}, {"Authorization": "Bearer nope"}):
        r = keyed.get("/v1/auth/check", headers=headers)
        assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer"
        assert r.json()["detail"] == {
            "field": "X-API-Key",
            "message": "missing or wrong API key (header X-API-Key)",
            "code": "unauthorized",
        }
    assert keyed.get("/v1/auth/check", headers={"X-API-Key": KEY}).status_code == 200  # a refusal locks nothing out
    assert keyed.get("/openapi.json").json()["paths"]["/v1/auth/check"]["get"]["security"]


def test_without_a_configured_key_the_check_accepts_any(client):
    for headers in ({}, {"X-API-Key": "anything"}):
        r = client.get("/v1/auth/check", headers=headers)
        assert r.status_code == 200 and r.json() == {"status": "ok", "key_required": False}


def test_the_key_check_works_when_reads_need_the_key(tmp_path):
    with make_client(make_settings(tmp_path, api_key=KEY, read_key_required=True)) as c:
        assert c.get("/v1/auth/check", headers={"X-API-Key": KEY}).status_code == 200
        assert c.get("/v1/auth/check").status_code == 401
