"""GET /health and /v1/actions: listing, reading, registering declared specs."""

from __future__ import annotations

import json
import re
from importlib import resources

from .conftest import make_client, make_settings


def _custom_spec(name: str = "poke") -> dict:
    spec = json.loads((resources.files("execplain.rules") / "specs" / "grasp_handle.json").read_text())
    spec["name"] = name
    return spec


def test_health_reports_ok_and_the_seeded_contents(client):
    body = client.get("/health").json()
    assert body["status"] == "ok"
    assert body["database"] == "sqlite"
    assert body["models"] == 3 and body["experiences"] == 150


def test_shipped_actions_are_listed(client):
    names = {a["name"]: a for a in client.get("/v1/actions").json()["actions"]}
    assert {"grasp_handle", "pull"} <= set(names)
    assert names["grasp_handle"]["parameters"] == ["dx", "dy", "dz"]
    assert names["pull"]["modes"] == ["short", "long"]


def test_one_action_is_read_by_name(client):
    body = client.get("/v1/actions/pull").json()
    assert body["kind"] == "constrained" and body["origin"] == "shipped"


def test_unknown_action_is_404_json(client):
    r = client.get("/v1/actions/no_such_action")
    assert r.status_code == 404
    assert r.json()["detail"]["code"] == "not_found"


def test_a_declared_spec_is_registered_and_usable(client):
    r = client.post("/v1/actions", json=_custom_spec())
    assert r.status_code == 201, r.text
    assert r.json()["origin"] == "registered"
    assert client.get("/v1/actions/poke").json()["name"] == "poke"
    rec = {
        "action": "poke",
        "context": {"handle_min": [0, 0, 0], "handle_max": [0.1, 0.1, 0.1]},
        "parameters": {"dx": 0.0, "dy": 0.0, "dz": 0.0},
        "success": True,
    }
    assert client.post("/v1/experiences", json={"experiences": [rec]}).status_code == 201


def test_registering_a_name_twice_is_409(client):
    assert client.post("/v1/actions", json=_custom_spec("twice")).status_code == 201
    r = client.post("/v1/actions", json=_custom_spec("twice"))
    assert r.status_code == 409 and r.json()["detail"]["field"] == "name"


def test_redefining_a_shipped_action_is_409(client):
    assert client.post("/v1/actions", json=_custom_spec("grasp_handle")).status_code == 409


def test_an_invalid_spec_is_422_naming_the_field(client):
    spec = _custom_spec("broken")
    spec["parameters"][0]["low"] = 1.0
    r = client.post("/v1/actions", json=spec)
    assert r.status_code == 422
    assert r.json()["detail"]["field"] == "parameters[0]"


def test_openapi_and_docs_are_served(client):
    doc = client.get("/openapi.json").json()
    assert "/v1/models/{model_id}/sample" in doc["paths"]
    assert client.get("/docs").status_code == 200


def test_docs_work_offline_every_asset_from_the_app(client):
    html = client.get("/docs").text
    refs = re.findall(r"""(?:src|href)=["']([^"']+)["']""", html) + re.findall(r"""url:\s*['"]([^'"]+)['"]""", html)
    assert refs and not [r for r in refs if re.match(r"^(?:[a-z]+:)?//", r)]  # no scheme://host, no //host
    assert '"validatorUrl": null' in html  # Swagger UI fetches no validator badge either
    for ref in refs:
        r = client.get(ref)
        assert r.status_code == 200, ref
    assert client.get("/docs-assets/swagger-ui-bundle.js").headers["content-type"].startswith(("application/javascript", "text/javascript"))
    assert client.get("/docs-assets/swagger-ui.css").headers["content-type"].startswith("text/css")


def test_health_counts_are_cached_and_a_workers_own_writes_show_at_once(tmp_path, drawer_records):
    with make_client(make_settings(tmp_path, health_ttl_s=3600)) as a, make_client(make_settings(tmp_path, health_ttl_s=0)) as b:
        assert a.get("/health").json()["experiences"] == b.get("/health").json()["experiences"] == 150
        b.post("/v1/experiences", json={"experiences": drawer_records[:3]})
        assert b.get("/health").json()["experiences"] == 153  # its own write: recounted at once
        assert a.get("/health").json()["experiences"] == 150  # another worker's: within health_ttl_s
        a.post("/v1/experiences", json={"experiences": drawer_records[3:4]})
        assert a.get("/health").json()["experiences"] == 154 == b.get("/health").json()["experiences"]
