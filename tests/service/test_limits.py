"""Limits on the work one client can cause: stored free-form JSON, spec size, registered actions,
listing bytes (with a cursor), waiting learns. Each answers its status naming the field."""

from __future__ import annotations

import asyncio
import copy
import json
import threading
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import func, select

from execplain.rules.errors import SpecError
from execplain.rules.spec import load_action, spec_from_dict
from execplain.rules.spec_check import SPEC_LIMITS
from execplain.service.api.middleware import BodyGuard
from execplain.service.limits import json_depth
from execplain.service.settings import Settings
from execplain.service.store import crud
from execplain.service.store.learn_queue import LearnTicketRow

from .conftest import make_client, make_settings


def _nested(depth: int) -> dict[str, Any]:
    d: dict[str, Any] = {}
    for _ in range(depth - 1):
        d = {"a": d}
    return d


def _record(client: Any) -> dict[str, Any]:
    rec = client.get("/v1/experiences", params={"limit": 1}).json()["experiences"][0]
    rec.pop("id")
    return rec


def _detail(r: Any) -> dict[str, Any]:
    return r.json()["detail"]


def test_json_depth_counts_levels_without_recursion():
    assert json_depth(1, 5) == 0 and json_depth({}, 5) == 1 and json_depth({"a": [1, {"b": []}]}, 5) == 4
    assert json_depth(_nested(100_000), 32) == 33  # stops as soon as it is over


def test_deep_diagnostics_are_refused_naming_the_field(client):
    rec = dict(_record(client), diagnostics=_nested(300))
    r = client.post("/v1/experiences", json={"experiences": [rec]})
    assert r.status_code == 422
    assert _detail(r)["field"] == "experiences[0].diagnostics" and _detail(r)["code"] == "too_deep"
    assert "32" in _detail(r)["message"] and "EXECPLAIN_MAX_JSON_DEPTH" in _detail(r)["message"]
    assert client.post("/v1/experiences", json={"experiences": [dict(rec, diagnostics=_nested(32))]}).status_code == 201


def test_large_diagnostics_are_refused_naming_the_field(tmp_path):
    with make_client(make_settings(tmp_path, max_json_bytes=1000)) as c:
        rec = _record(c)
        r = c.post("/v1/experiences", json={"experiences": [rec, dict(rec, diagnostics={"log": "x" * 2000})]})
        assert r.status_code == 422
        assert _detail(r)["field"] == "experiences[1].diagnostics" and _detail(r)["code"] == "too_large"
        assert "1000" in _detail(r)["message"]
        assert c.post("/v1/experiences", json={"experiences": [dict(rec, diagnostics={"log": "x" * 500})]}).status_code == 201


def test_a_deep_row_stored_before_the_limit_does_not_break_listings(client):
    rec = dict(_record(client), diagnostics=_nested(300))  # deeper than orjson writes (255)
    with client.app.state.services.db.write() as session:
        (eid,) = crud.add_experiences(session, [rec])
    r = client.get("/v1/experiences", params={"limit": 1000})
    assert r.status_code == 200
    listed = next(e for e in r.json()["experiences"] if e["id"] == eid)
    assert json_depth(listed["diagnostics"], 400) == 300


def _spec(**changes: Any) -> dict[str, Any]:
    doc = copy.deepcopy(load_action("grasp_handle").to_dict())
    doc["name"] = "big_grasp"
    doc.update(changes)
    return doc


@pytest.mark.parametrize(
    "section, make",
    [
        ("definitions", lambda doc: {f"d{i}": "dx" for i in range(SPEC_LIMITS["definitions"] + 1)}),
        ("relations", lambda doc: [dict(doc["relations"][0], name=f"r{i}") for i in range(SPEC_LIMITS["relations"] + 1)]),
        ("axioms", lambda doc: [doc["axioms"][0]] * (SPEC_LIMITS["axioms"] + 1)),
        ("context", lambda doc: [{"name": f"c{i}"} for i in range(SPEC_LIMITS["context"] + 1)]),
    ],
)
def test_a_spec_over_a_section_limit_is_a_spec_error_naming_the_section(section, make):
    doc = _spec()
    doc[section] = make(doc)
    with pytest.raises(SpecError) as err:
        spec_from_dict(doc)
    assert err.value.field == section and str(SPEC_LIMITS[section]) in err.value.message


def test_an_ordinal_relation_and_a_mode_have_a_bounded_number_of_values():
    doc = copy.deepcopy(load_action("pull").to_dict())
    n = SPEC_LIMITS["relation_values"] + 1
    ordinal = next(i for i, r in enumerate(doc["relations"]) if "cuts" in r)
    doc["relations"][ordinal] = dict(doc["relations"][ordinal], cuts=list(range(n - 1)), values=[f"v{i}" for i in range(n)])
    with pytest.raises(SpecError) as err:
        spec_from_dict(doc)
    assert err.value.field == f"relations[{ordinal}].values" and str(SPEC_LIMITS["relation_values"]) in err.value.message
    doc = copy.deepcopy(load_action("pull").to_dict())
    n = 1000  # learning such a mode answered 500
    doc["mode"] = dict(doc["mode"], cuts=[i / n for i in range(n - 1)], values=[f"m{i}" for i in range(n)])
    with pytest.raises(SpecError) as err:
        spec_from_dict(doc)
    assert err.value.field == "mode.values"


def test_a_spec_over_the_byte_limit_is_refused():
    doc = _spec(description="x" * (SPEC_LIMITS["bytes"] + 1))
    with pytest.raises(SpecError, match="bytes"):
        spec_from_dict(doc)


def test_a_huge_spec_is_refused_over_rest_naming_the_section(client):
    doc = _spec(definitions={f"d{i}": "dx" for i in range(20_000)})
    r = client.post("/v1/actions", json=doc)
    assert r.status_code == 422 and _detail(r)["field"] == "definitions"
    assert client.get("/v1/actions/big_grasp").status_code == 404


def test_registered_actions_are_capped(tmp_path):
    with make_client(make_settings(tmp_path, max_actions=2)) as c:
        for i in range(2):
            assert c.post("/v1/actions", json=_spec(name=f"mine_{i}")).status_code == 201
        r = c.post("/v1/actions", json=_spec(name="mine_2"))
        assert r.status_code == 429 and _detail(r)["field"] == "name" and "EXECPLAIN_MAX_ACTIONS" in _detail(r)["message"]
        assert c.put("/v1/actions/mine_1", json=_spec(name="mine_1", description="again")).status_code == 200  # redefining is no new one
        assert c.get("/v1/actions/mine_2").status_code == 404


def _all_pages(c: Any, path: str, key: str, **params: Any) -> tuple[list[dict[str, Any]], int]:
    rows, cursor, pages = [], None, 0
    while True:
        q = dict(params, **({"cursor": cursor} if cursor else {}))
        body = c.get(path, params=q).json()
        rows += body[key]
        pages += 1
        cursor = body["next_cursor"]
        if cursor is None:
            return rows, pages


def test_a_listing_stops_at_its_byte_budget_and_continues_by_cursor(tmp_path):
    with make_client(make_settings(tmp_path, max_listing_bytes=20_000)) as c:
        rec = _record(c)
        ids = c.post("/v1/experiences", json={"experiences": [dict(rec, diagnostics={"log": "x" * 9_000}) for _ in range(6)]}).json()["ids"]
        first = c.get("/v1/experiences", params={"offset": 150, "limit": 100})
        assert first.status_code == 200 and len(first.content) < 20_000 + 10_000
        body = first.json()
        assert [e["id"] for e in body["experiences"]] == ids[:2] and body["total"] == 156 and body["next_cursor"] == str(ids[1])
        rows, pages = _all_pages(c, "/v1/experiences", "experiences", limit=1000)
        assert [e["id"] for e in rows] == list(range(1, 157)) and pages >= 4  # every row once, in order, the big ones two a page
        one = c.get("/v1/experiences", params={"offset": 150, "limit": 1, "cursor": "0"}).json()  # offset counts after the cursor
        assert [e["id"] for e in one["experiences"]] == [ids[0]] and one["next_cursor"] == str(ids[0])


def test_limit_alone_gives_a_cursor_while_rows_remain_and_none_at_the_end(client):
    body = client.get("/v1/experiences", params={"limit": 100}).json()
    assert len(body["experiences"]) == 100 and body["next_cursor"] == "100"
    rest = client.get("/v1/experiences", params={"limit": 100, "cursor": body["next_cursor"]}).json()
    assert [e["id"] for e in rest["experiences"]] == list(range(101, 151)) and rest["next_cursor"] is None
    assert client.get("/v1/experiences", params={"cursor": "x1"}).status_code == 422


def test_models_and_actions_listings_page_by_cursor(tmp_path):
    with make_client(make_settings(tmp_path, max_listing_bytes=1)) as c:  # one row a page
        models, pages = _all_pages(c, "/v1/models", "models")
        assert [m["id"] for m in models] == [1, 2, 3] and pages == 3
        assert c.get("/v1/models").json()["total"] == 3
        actions, pages = _all_pages(c, "/v1/actions", "actions")
        assert [a["name"] for a in actions] == sorted(a["name"] for a in actions) and pages == len(actions) >= 3
    (tmp_path / "b").mkdir()
    with make_client(make_settings(tmp_path / "b")) as c:  # the default budget lists them in one page, as before
        body = c.get("/v1/models").json()
        assert len(body["models"]) == 3 and body["next_cursor"] is None
        assert body["models"][0]["created_at"].endswith("Z")


def test_waiting_learns_of_one_key_are_bounded_and_the_rest_answer_409(tmp_path):
    with make_client(make_settings(tmp_path, max_waiting_learns=1)) as c:
        queue = c.app.state.services.learns
        codes: list[int] = []
        with queue.turn("pull", "cup"):  # a learn holds the key
            waiting = threading.Thread(
                target=lambda: codes.append(c.post("/v1/models", json={"action": "pull", "object": "cup"}).status_code)
            )
            waiting.start()
            while not _tickets(c, 2):
                pass
            r = c.post("/v1/models", json={"action": "pull", "object": "cup"})
            assert r.status_code == 409 and _detail(r)["code"] == "busy" and _detail(r)["field"] == "object"
            assert r.headers["Retry-After"] == "5" and "EXECPLAIN_MAX_WAITING_LEARNS" in _detail(r)["message"]
            assert c.post("/v1/models", json={"action": "grasp_handle", "object": "drawer_handle"}).status_code == 201  # another key
            assert codes == []  # the waiting one waits
        waiting.join(60)
        assert codes == [201]
        assert _tickets(c, 0)


def _tickets(c: Any, n: int) -> bool:
    with c.app.state.services.db.session() as session:
        return int(session.scalar(select(func.count(LearnTicketRow.id))) or 0) == n


def test_a_ticket_of_a_process_that_is_gone_is_dropped(tmp_path):
    with make_client(make_settings(tmp_path)) as c:
        db = c.app.state.services.db
        with db.write() as session:
            session.add(
                LearnTicketRow(action="pull", object_key="cup", host=__import__("socket").gethostname(), pid=2**22 + 7, started="1")
            )
        assert c.post("/v1/models", json={"action": "pull", "object": "cup"}).status_code == 201
        assert _tickets(c, 0)


def test_the_api_key_must_be_one_a_client_can_send():
    for bad in ("café", "key\n", " key", "key "):
        with pytest.raises(ValueError, match="API key"):
            Settings(api_key=bad)
    assert Settings(api_key="").api_key is None
    assert Settings(api_key="s3cret-~!").api_key is not None


def test_a_stalled_body_answers_408_and_closes():
    sent: list[dict[str, Any]] = []

    async def app(scope: Any, receive: Any, send: Any) -> None:  # pragma: no cover - never reached
        raise AssertionError("the app must not see a partial body")

    async def receive() -> dict[str, Any]:
        if not sent and not getattr(receive, "once", False):
            receive.once = True  # type: ignore[attr-defined]
            return {"type": "http.request", "body": b'{"exp', "more_body": True}
        await asyncio.sleep(3600)
        raise AssertionError

    async def send(message: dict[str, Any]) -> None:
        sent.append(message)

    guard = BodyGuard(app, max_bytes=1000, timeout_s=0.05)
    scope = {
        "type": "http",
        "method": "POST",
        "path": "/v1/experiences",
        "headers": [(b"content-type", b"application/json"), (b"content-length", b"100")],
    }
    asyncio.run(guard(scope, receive, send))
    assert sent[0]["status"] == 408 and (b"connection", b"close") in sent[0]["headers"]
    detail = json.loads(sent[1]["body"])["detail"]
    assert detail["field"] == "body" and detail["code"] == "timeout" and "5 bytes came" in detail["message"]


def test_settings_have_documented_defaults():
    doc = (Path(__file__).resolve().parents[2] / "docs" / "security.md").read_text()
    for name in (
        "max_json_depth",
        "max_json_bytes",
        "max_actions",
        "max_listing_bytes",
        "max_open_jobs",
        "body_timeout_s",
        "max_waiting_learns",
        "max_body_bytes",
    ):
        field = Settings.model_fields[name]
        assert f"EXECPLAIN_{name.upper()}" in doc and field.description
        assert f"`{field.default}`" in doc or f"{field.default:,}" in doc or str(field.default) in doc
