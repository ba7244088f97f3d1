"""Idempotency-Key on writes: a retry answers the first result and stores nothing twice; the same
key with another body is refused; concurrent duplicates store once."""

from __future__ import annotations

import json
import uuid
from concurrent.futures import ThreadPoolExecutor
from importlib import resources

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from execplain.service.store.idempotency import fingerprint

from .conftest import DRAWER_CONTEXT, make_client, make_settings

HEADER = "Idempotency-Key"


def _key() -> str:
    return uuid.uuid4().hex


def _total(client) -> int:
    return int(client.get("/v1/experiences", params={"limit": 1}).json()["total"])


def test_a_retried_batch_answers_the_first_ids_and_stores_once(shared_client, drawer_records):
    key, body = _key(), {"experiences": drawer_records[:4]}
    before = _total(shared_client)
    first = shared_client.post("/v1/experiences", json=body, headers={HEADER: key})
    again = shared_client.post("/v1/experiences", json=body, headers={HEADER: key})
    assert first.status_code == again.status_code == 201
    assert again.json() == first.json() and len(first.json()["ids"]) == 4
    assert again.headers.get("idempotent-replayed") == "true" and "idempotent-replayed" not in first.headers
    assert _total(shared_client) == before + 4


def test_the_same_key_with_another_body_is_422_naming_the_header(shared_client, drawer_records):
    key = _key()
    assert shared_client.post("/v1/experiences", json={"experiences": drawer_records[:2]}, headers={HEADER: key}).status_code == 201
    before = _total(shared_client)
    r = shared_client.post("/v1/experiences", json={"experiences": drawer_records[2:4]}, headers={HEADER: key})
    assert r.status_code == 422
    assert r.json()["detail"]["field"] == HEADER and r.json()["detail"]["code"] == "idempotency_key_reused"
    assert _total(shared_client) == before


def test_a_malformed_key_is_422(shared_client, drawer_records):
    for bad in ("x" * 256, "has space", "\u00e9".encode("latin-1")):
        r = shared_client.post("/v1/experiences", json={"experiences": drawer_records[:1]}, headers={HEADER: bad})
        assert r.status_code == 422 and r.json()["detail"]["field"] == HEADER


def test_keys_are_per_endpoint(shared_client, drawer_records):
    key = _key()
    posted = shared_client.post("/v1/experiences", json={"experiences": drawer_records[:1]}, headers={HEADER: key})
    sampled = shared_client.post("/v1/models/1/sample", json={"context": DRAWER_CONTEXT, "seed": 3}, headers={HEADER: key})
    assert posted.status_code == 201 and sampled.status_code == 200 and "samples" in sampled.json()


def test_a_failed_write_is_not_remembered(shared_client, drawer_records):
    key, bad = _key(), {"experiences": [dict(drawer_records[0], context={"handle_min": [0.1]})]}
    assert shared_client.post("/v1/experiences", json=bad, headers={HEADER: key}).status_code == 422
    # the key stays free: the same request is checked again, not answered from a store
    assert shared_client.post("/v1/experiences", json=bad, headers={HEADER: key}).status_code == 422


def test_a_retried_sample_answers_the_same_stored_samples(shared_client):
    key = _key()
    body = {"context": DRAWER_CONTEXT, "count": 3, "include_rejected": True}  # no seed: a retry must not draw again
    first = shared_client.post("/v1/models/1/sample", json=body, headers={HEADER: key}).json()
    again = shared_client.post("/v1/models/1/sample", json=body, headers={HEADER: key}).json()
    assert again == first
    nxt = shared_client.post("/v1/models/1/sample", json={"context": DRAWER_CONTEXT, "seed": 1}).json()["samples"][0]["id"]
    assert nxt == max(s["id"] for s in first["samples"] + first["rejected"]) + 1  # the retry stored no rows


def test_a_retry_that_rebuilds_the_body_is_the_same_request(shared_client):
    key = _key()
    body = {"context": DRAWER_CONTEXT, "count": 2, "include_rejected": True}
    first = shared_client.post("/v1/models/1/sample", content=json.dumps(body), headers={HEADER: key, "content-type": "application/json"})
    rebuilt = json.dumps(dict(reversed(list(body.items()))), indent=2)  # keys in another order, other whitespace
    again = shared_client.post("/v1/models/1/sample", content=rebuilt, headers={HEADER: key, "content-type": "application/json"})
    assert again.status_code == 200 and again.headers.get("idempotent-replayed") == "true" and again.json() == first.json()
    other = dict(body, count=3)  # a different request under the same key is still refused
    r = shared_client.post("/v1/models/1/sample", json=other, headers={HEADER: key})
    assert r.status_code == 422 and r.json()["detail"]["code"] == "idempotency_key_reused"


def test_fingerprints_ignore_json_layout_and_query_order_but_not_values():
    assert fingerprint(b"b=2&a=1", b'{"x": [1, 2], "y": {"b": 1, "a": 2}}') == fingerprint(b"a=1&b=2", b'{"y":{"a":2,"b":1},"x":[1,2]}')
    assert fingerprint(b"", b'{"x": 1}') != fingerprint(b"", b'{"x": 2}')
    assert fingerprint(b"", b'{"x": [1, 2]}') != fingerprint(b"", b'{"x": [2, 1]}')
    assert fingerprint(b"a=1", b"") != fingerprint(b"a=2", b"")
    assert fingerprint(b"", b"not json") == fingerprint(b"", b"not json") != fingerprint(b"", b"not  json")


def test_a_retried_learn_answers_the_same_version(tmp_path, drawer_records):
    with make_client(make_settings(tmp_path, seed_on_start=False)) as c:
        c.post("/v1/experiences", json={"experiences": drawer_records[:24]})  # small: each learn fits a GP
        key, body = _key(), {"action": "grasp_handle", "object": "drawer_handle"}
        first = c.post("/v1/models", json=body, headers={HEADER: key})
        again = c.post("/v1/models", json=body, headers={HEADER: key})
        assert first.status_code == again.status_code == 201 and again.json() == first.json()
        assert c.get("/v1/models").json()["total"] == 1  # learned once


def test_a_retried_registration_answers_the_first(tmp_path):
    spec = json.loads((resources.files("execplain.rules") / "specs" / "grasp_handle.json").read_text())
    spec["name"] = "poke_once"
    with make_client(make_settings(tmp_path)) as c:
        key = _key()
        first = c.post("/v1/actions", json=spec, headers={HEADER: key})
        again = c.post("/v1/actions", json=spec, headers={HEADER: key})
        assert first.status_code == again.status_code == 201 and again.json() == first.json()
        assert c.post("/v1/actions", json=spec).status_code == 409  # without the key: already registered


def test_concurrent_duplicates_store_once(client, drawer_records):
    key, body = _key(), {"experiences": drawer_records[:5]}

    def post(_: int) -> tuple[int, list[int]]:
        r = client.post("/v1/experiences", json=body, headers={HEADER: key})
        return r.status_code, r.json()["ids"]

    with ThreadPoolExecutor(8) as pool:
        answers = list(pool.map(post, range(16)))
    assert {status for status, _ in answers} == {201}
    assert len({tuple(ids) for _, ids in answers}) == 1
    assert _total(client) == 150 + 5


def test_concurrent_duplicate_samples_store_once(client):
    key, body = _key(), {"context": DRAWER_CONTEXT, "count": 2}

    def post(_: int) -> list[int]:
        return [s["id"] for s in client.post("/v1/models/1/sample", json=body, headers={HEADER: key}).json()["samples"]]

    with ThreadPoolExecutor(8) as pool:
        answers = list(pool.map(post, range(16)))
    assert len({tuple(a) for a in answers}) == 1
    client.app.state.services.writer.flush()
    nxt = client.post("/v1/models/1/sample", json={"context": DRAWER_CONTEXT, "seed": 0}).json()["samples"][0]["id"]
    summary = client.post("/v1/models/1/sample", json=body, headers={HEADER: key}).json()["summary"]
    assert nxt == answers[0][0] + 2 + summary["stored_rejected"]  # one request's rows, not sixteen


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.integers(0, 3), min_size=1, max_size=8))
def test_stored_batches_are_the_distinct_keys_whatever_the_retries(shared_client, drawer_records, picks):
    run = _key()
    before = _total(shared_client)
    answers: dict[int, list[int]] = {}
    for k in picks:
        body = {"experiences": drawer_records[k * 2 : k * 2 + 2]}
        ids = shared_client.post("/v1/experiences", json=body, headers={HEADER: f"{run}-{k}"}).json()["ids"]
        assert answers.setdefault(k, ids) == ids
    assert _total(shared_client) == before + 2 * len(set(picks))
