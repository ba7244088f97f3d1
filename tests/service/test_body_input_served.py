"""Hostile request bodies (lone surrogates, bad UTF-8, gzip, deep nesting, wrong content types,
a missing model), as raw bytes to the real ``execplain serve`` (uvicorn): each a 4xx
naming the field, none a 500, and nothing stored."""

from __future__ import annotations

import gzip
import json

import httpx
import pytest

from tests.serving import running_server

pytestmark = pytest.mark.slow  # a real server: the full lane runs these (docs/contributing.md)

JSON = {"content-type": "application/json"}
GRASP = (
    b'{"action": "grasp_handle", "object": "drawer_handle", "context": {"handle_min": [0.71, -0.21, 0.58], '
    b'"handle_max": [0.89, 0.18, 0.69]}, "parameters": {"dx": -0.12, "dy": 0.0, "dz": 0.0}, "success": true}'
)

CASES = [  # (path, body bytes, headers, status, field)
    ("/v1/experiences", b'{"experiences": [' + GRASP.replace(b'"drawer_handle"', b'"\\ud800"') + b"]}", JSON, 422, "experiences[0].object"),
    ("/v1/models", b'{"action": "grasp_handle", "object": "\\ud800"}', JSON, 422, "object"),
    ("/v1/models", b'{"action": "\\ud800"}', JSON, 422, "action"),
    ("/v1/models/transfer", b'{"action": "grasp_handle", "object": "\\udc00x"}', JSON, 422, "object"),
    ("/v1/models", b'{"action": "gr\xffasp_handle"}', JSON, 422, "body"),
    ("/v1/models", gzip.compress(b'{"action": "grasp_handle"}'), {**JSON, "content-encoding": "gzip"}, 415, "content-encoding"),
    ("/v1/models", b"[" * 100_000 + b"]" * 100_000, JSON, 422, "body"),
    ("/v1/models/1/sample", b'{"context": ' + b"[" * 100_000 + b"]" * 100_000 + b"}", JSON, 422, "body"),
    ("/v1/models", b'{"action": "grasp_handle"}', {"content-type": "text/plain"}, 415, "content-type"),
    ("/v1/models", b'{"action": "grasp_handle"}', {}, 415, "content-type"),
    (
        "/v1/experiences",
        b'{"experiences": [' + GRASP.replace(b'"success"', b'"model_id": 999, "success"') + b"]}",
        JSON,
        404,
        "experiences[0].model_id",
    ),
]


@pytest.mark.slow
def test_hostile_bodies_are_4xx_naming_the_field_on_a_real_server(tmp_path):
    with running_server(tmp_path / "served.db", tmp_path / "server.log") as url, httpx.Client(base_url=url, timeout=60) as c:
        spec = dict(c.get("/v1/actions/grasp_handle").json()["spec"], name="grasp_noted", description="\ud800")
        spec_body = json.dumps(spec).encode()  # the lone surrogate as its \u escape
        cases = [*CASES, ("/v1/actions", spec_body, JSON, 422, "description")]
        before = (
            c.get("/v1/experiences", params={"limit": 1}).json()["total"],
            c.get("/v1/models").json()["total"],
            len(c.get("/v1/actions").json()["actions"]),
        )
        for path, body, headers, status, field in cases:
            r = c.post(path, content=body, headers=headers)
            assert r.status_code == status and r.json()["detail"]["field"] == field, (path, body[:80], r.text)
        r = c.post(
            "/v1/models",
            content=b'{"action": "grasp_handle"}',
            headers=[("content-type", "application/json"), ("idempotency-key", "a"), ("idempotency-key", "b")],
        )
        assert r.status_code == 422 and r.json()["detail"]["field"] == "Idempotency-Key", r.text
        after = (
            c.get("/v1/experiences", params={"limit": 1}).json()["total"],
            c.get("/v1/models").json()["total"],
            len(c.get("/v1/actions").json()["actions"]),
        )
        assert after == before
        assert "Traceback" not in (tmp_path / "server.log").read_text()
