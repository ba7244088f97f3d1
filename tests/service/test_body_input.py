"""Every request body is JSON text the store can hold, or a 4xx naming what is wrong: a lone
surrogate in any string (value or key) is 422 naming that field and stores nothing; a body that
is not UTF-8, nests too deeply, is not declared application/json, or comes compressed is refused
naming the body or the header; the short paths answer these as the FastAPI routes do."""

from __future__ import annotations

import gzip
import json
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .conftest import DRAWER_CONTEXT, GOOD_GRASP

JSON = {"content-type": "application/json"}
GRASP = {"action": "grasp_handle", "object": "drawer_handle", "context": DRAWER_CONTEXT, "parameters": GOOD_GRASP, "success": True}

# (route, a valid body, the path of a string in it) for the strings users post
TARGETS: list[tuple[str, dict[str, Any], list[Any]]] = [
    ("/v1/experiences", {"experiences": [GRASP]}, ["experiences", 0, "object"]),
    ("/v1/experiences", {"experiences": [GRASP]}, ["experiences", 0, "action"]),
    ("/v1/experiences", {"experiences": [dict(GRASP, robot_id="r1")]}, ["experiences", 0, "robot_id"]),
    ("/v1/experiences", {"experiences": [dict(GRASP, source="robot")]}, ["experiences", 0, "source"]),
    ("/v1/experiences", {"experiences": [GRASP, dict(GRASP, diagnostics={"note": "ok"})]}, ["experiences", 1, "diagnostics", "note"]),
    ("/v1/models", {"action": "grasp_handle", "object": "drawer_handle"}, ["object"]),
    ("/v1/models", {"action": "grasp_handle"}, ["action"]),
    ("/v1/models/transfer", {"action": "grasp_handle", "object": "oven_handle"}, ["object"]),
    ("/v1/models/1/sample", {"context": DRAWER_CONTEXT, "seed": 1}, ["context"]),  # a string where numbers belong
    ("/v1/actions", {}, ["description"]),  # the body is an action spec (spec_doc): its paths start at the root
]
KEY_TARGETS: list[tuple[str, dict[str, Any], list[Any]]] = [  # (route, body, path of an object whose new key holds it)
    ("/v1/experiences", {"experiences": [dict(GRASP, diagnostics={})]}, ["experiences", 0, "diagnostics"]),
    ("/v1/models/1/explain", {"context": DRAWER_CONTEXT, "parameters": GOOD_GRASP}, ["context"]),
]


def _path_text(path: list[Any]) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else (f".{p}" if i else str(p)) for i, p in enumerate(path))


def _escaped(text: str) -> str:
    """How an error names a key holding a surrogate: the surrogate as its \\u escape."""
    return text.encode("utf-8", "backslashreplace").decode("utf-8")


def _put(doc: Any, path: list[Any], value: Any) -> None:
    for p in path[:-1]:
        doc = doc[p]
    doc[path[-1]] = value


# a string with one unpaired surrogate somewhere in it (hypothesis's text never holds surrogates)
LONE = st.builds(lambda a, s, b: a + chr(s) + b, st.text(max_size=4), st.integers(0xD800, 0xDFFF), st.text(max_size=4))


@pytest.fixture(scope="module")
def spec_doc(shared_client) -> dict[str, Any]:
    doc = shared_client.get("/v1/actions/grasp_handle").json()["spec"]
    return dict(doc, name="grasp_with_a_note")


def _stored(client: Any) -> tuple[int, int, int]:
    return (
        client.get("/v1/experiences", params={"limit": 1}).json()["total"],
        client.get("/v1/models", params={"limit": 1}).json()["total"],
        len(client.get("/v1/actions").json()["actions"]),
    )


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(target=st.sampled_from(TARGETS + KEY_TARGETS), text=LONE)
def test_a_lone_surrogate_in_any_string_is_422_naming_that_field_and_stores_nothing(shared_client, spec_doc, target, text):
    route, body, path = target
    doc = json.loads(json.dumps(body))
    if route == "/v1/actions":
        doc = dict(spec_doc)
    if target in KEY_TARGETS:
        _put(doc, path + [text], 1)
        field = _path_text(path) + "." + _escaped(text)
    else:
        _put(doc, path, text)
        field = _path_text(path)
    before = _stored(shared_client)
    r = shared_client.post(route, content=json.dumps(doc), headers=JSON)  # ensure_ascii: the surrogate as a \u escape
    assert r.status_code == 422, r.text
    assert r.json()["detail"]["field"] == field and "lone surrogate" in r.json()["detail"]["message"]
    assert _stored(shared_client) == before


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(min_size=1, max_size=8))
def test_any_valid_unicode_string_is_stored_as_posted(shared_client, text):
    # free text (names follow rules.names); astral characters travel as a surrogate pair of \u
    # escapes: paired, they are no lone surrogate
    r = shared_client.post("/v1/experiences", content=json.dumps({"experiences": [dict(GRASP, diagnostics={"note": text})]}), headers=JSON)
    assert r.status_code == 201, r.text
    total = shared_client.get("/v1/experiences", params={"limit": 1}).json()["total"]
    stored = shared_client.get("/v1/experiences", params={"offset": total - 1, "limit": 1}).json()["experiences"][0]
    assert stored["id"] == r.json()["ids"][0] and stored["diagnostics"] == {"note": text}


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    junk=st.sampled_from([b"\xff", b"\xc3(", b"\x80", b"\xed\xa0\x80", b"\xf8\x88\x80\x80\x80", b"\xe2\x82"]),
    route=st.sampled_from(["/v1/experiences", "/v1/models", "/v1/models/1/sample", "/v1/actions"]),
)
def test_a_body_that_is_not_utf8_is_422_naming_the_body(shared_client, junk, route):
    before = _stored(shared_client)
    body = json.dumps({"experiences": [GRASP]}).encode().replace(b"drawer_handle", b"drawer" + junk + b"handle")
    r = shared_client.post(route, content=body, headers=JSON)
    assert r.status_code == 422, r.text
    assert r.json()["detail"]["field"] == "body" and r.json()["detail"]["message"].startswith("not UTF-8: byte")
    assert _stored(shared_client) == before


def _body_routes(client: Any) -> list[str]:
    """Every path of the API whose POST or PUT takes a body (from the OpenAPI document)."""
    paths = client.get("/openapi.json").json()["paths"]
    out = []
    for path, ops in paths.items():
        for method in ("post", "put"):
            if "requestBody" in ops.get(method, {}):
                out.append(f"{method.upper()} " + path.replace("{model_id}", "1").replace("{name}", "grasp_handle"))
    return out


@pytest.mark.parametrize(
    "headers, field, words",
    [
        ({"content-type": "text/plain"}, "content-type", "expected application/json (got text/plain)"),
        (
            {"content-type": "application/x-www-form-urlencoded"},
            "content-type",
            "expected application/json (got application/x-www-form-urlencoded)",
        ),
        ({}, "content-type", "expected application/json (none given)"),
        ({"content-type": "application/json", "content-encoding": "gzip"}, "content-encoding", "Content-Encoding gzip is not supported"),
    ],
)
def test_a_body_not_sent_as_plain_json_is_415_naming_the_header_on_every_route(shared_client, headers, field, words):
    routes = _body_routes(shared_client)
    assert len(routes) >= 8  # experiences, models, transfer, sample, predict, explain, diagnose, actions, ...
    before = _stored(shared_client)
    body = json.dumps({"action": "grasp_handle", "context": DRAWER_CONTEXT}).encode()
    if "content-encoding" in headers:
        body = gzip.compress(body)
    for route in routes:
        method, path = route.split(" ")
        r = shared_client.request(method, path, content=body, headers=headers)
        assert r.status_code == 415, (route, r.text)
        assert r.json()["detail"] == {"field": field, "message": r.json()["detail"]["message"], "code": "unsupported_media_type"}
        assert words in r.json()["detail"]["message"], route
    assert _stored(shared_client) == before


def test_a_form_post_is_415(shared_client):
    r = shared_client.post("/v1/models", data={"action": "grasp_handle"})
    assert r.status_code == 415 and r.json()["detail"]["field"] == "content-type"


@pytest.mark.parametrize("depth", [1_500, 100_000])
@pytest.mark.parametrize("route", ["/v1/models", "/v1/experiences", "/v1/models/1/sample", "/v1/models/1/predict"])
def test_json_nested_too_deeply_is_422_naming_the_body(shared_client, route, depth):
    for body in (b"[" * depth + b"]" * depth, b'{"context": ' + b"[" * depth + b"]" * depth + b"}"):
        r = shared_client.post(route, content=body, headers=JSON)
        assert r.status_code == 422, r.text
        assert r.json()["detail"] == {"field": "body", "message": r.json()["detail"]["message"], "code": "invalid"}
        assert r.json()["detail"]["message"].startswith("JSON nested too deeply")


def test_a_deep_body_that_also_holds_an_overflowing_number_is_named_too_deep(shared_client):
    body = b'{"context": ' + b"[" * 5000 + b"1e999" + b"]" * 5000 + b"}"  # the guard's own parse gives up on it
    r = shared_client.post("/v1/models/1/sample", content=body, headers=JSON)
    assert r.status_code == 422 and r.json()["detail"]["message"].startswith("JSON nested too deeply"), r.text


@pytest.fixture(scope="module")
def pair(short_and_plain_apps):
    return short_and_plain_apps


BAD_BODIES = [
    (json.dumps({"context": {"handle_min": "\ud800"}}).encode(), JSON),
    (json.dumps({"context": {"\udfff": [1]}}).encode(), JSON),
    (b'{"context": {"handle_min": "\xff"}}', JSON),
    (b"[" * 3000 + b"]" * 3000, JSON),
    (json.dumps({"context": DRAWER_CONTEXT}).encode(), {"content-type": "text/plain"}),
    (json.dumps({"context": DRAWER_CONTEXT}).encode(), {}),
    (gzip.compress(json.dumps({"context": DRAWER_CONTEXT}).encode()), {**JSON, "content-encoding": "gzip"}),
]


@pytest.mark.parametrize("kind", ["sample", "explain", "predict"])
@pytest.mark.parametrize(
    "body, headers", BAD_BODIES, ids=["surrogate", "surrogate-key", "not-utf8", "deep", "text-plain", "no-type", "gzip"]
)
def test_the_short_paths_refuse_these_bodies_as_fastapi_does(pair, kind, body, headers):
    fast, plain = pair
    a = fast.post(f"/v1/models/1/{kind}", content=body, headers=headers)
    b = plain.post(f"/v1/models/1/{kind}", content=body, headers=headers)
    assert 400 <= a.status_code < 500 and a.status_code == b.status_code and a.json() == b.json(), (a.text, b.text)
    assert a.json()["detail"]["field"] in ("body", "content-type", "content-encoding", "context.handle_min", "context.\\udfff")
