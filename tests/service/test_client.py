"""execplain.client.Client against a real ``execplain serve``: typed answers for every verb, the
project's errors with the server's field, retries that store nothing twice (a lost answer, a
server killed with SIGKILL mid-write and restarted), and the retry policy on a mock transport."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import pytest

from execplain.client import (
    AuthError,
    Client,
    Diagnosis,
    Explanation,
    Model,
    NotFoundError,
    Page,
    Prediction,
    SampleResult,
    SampleWhy,
    ServiceError,
)
from execplain.rules.errors import InputError, LearningError, ModeNotLearnedError, SamplingError
from tests.serving import ROOT, free_port, running_server
from tests.synthetic import grasp_experiences

from .conftest import BAD_GRASP, DRAWER_CONTEXT, GOOD_GRASP

pytestmark = pytest.mark.slow  # a real server: the full lane runs these (docs/contributing.md)


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory):
    tmp = tmp_path_factory.mktemp("client")
    with running_server(tmp / "client.db", tmp / "server.log") as url:
        yield url


@pytest.fixture
def client(server: str):
    with Client(server, timeout=30) as c:
        yield c


def test_sample_returns_typed_samples_and_the_same_as_rest_for_the_same_seed(client: Client, server: str) -> None:
    result = client.sample(1, DRAWER_CONTEXT, count=3, seed=7)
    assert isinstance(result, SampleResult) and len(result.samples) == 3
    assert result.summary.seed == 7 and result.summary.method == "guided"
    rest = httpx.post(f"{server}/v1/models/1/sample", json={"context": DRAWER_CONTEXT, "count": 3, "seed": 7}).json()
    assert [s.parameters for s in result.samples] == [s["parameters"] for s in rest["samples"]]
    assert all(s.success_mean is not None and set(s.parameters) == {"dx", "dy", "dz"} for s in result.samples)


def test_why_explain_predict_diagnose_models_and_model_answer_typed_objects(client: Client) -> None:
    sample = client.sample(1, DRAWER_CONTEXT, seed=1).samples[0]
    why = client.why(sample.id)
    assert isinstance(why, SampleWhy) and why.accepted and why.explanation.accepted
    bad = client.explain(1, DRAWER_CONTEXT, BAD_GRASP)
    assert isinstance(bad, Explanation) and not bad.accepted and bad.violated
    assert bad.counterfactual is not None and bad.counterfactual.verified
    assert all(isinstance(lit.margin, float) for lit in bad.literals)
    preds = client.predict(1, DRAWER_CONTEXT, [GOOD_GRASP, BAD_GRASP])
    assert all(isinstance(p, Prediction) for p in preds) and preds[0].success_mean > preds[1].success_mean
    diagnosis = client.diagnose(1, DRAWER_CONTEXT, BAD_GRASP, severity="severe")
    assert isinstance(diagnosis, Diagnosis) and diagnosis.method == "violation" and diagnosis.diagnoses
    page = client.models(object="drawer_handle")
    assert isinstance(page, Page) and page.total >= 1 and all(isinstance(m, Model) for m in page.items)
    model = client.model(page.items[0].id)
    assert model.object == "drawer_handle" and model.experience_ids and model.modes


def test_record_then_learn_gives_a_new_model_version(client: Client) -> None:
    records = grasp_experiences(40, seed=3)
    for r in records:
        r["object"] = "client_handle"
    ids = client.record(records)
    assert len(ids) == 40 and len(set(ids)) == 40
    model = client.learn("grasp_handle", "client_handle", seed=0)
    assert isinstance(model, Model) and model.object == "client_handle" and set(model.experience_ids or ()) == set(ids)


def test_bad_input_raises_input_error_naming_the_servers_field(client: Client) -> None:
    with pytest.raises(InputError) as err:
        client.explain(1, {"handle_min": [0.7, "x", 0.5], "handle_max": [0.9, 0.2, 0.7]}, GOOD_GRASP)
    assert err.value.field == "context.handle_min[1]"
    with pytest.raises(InputError) as err:
        client.sample(1, DRAWER_CONTEXT, count=0)
    assert err.value.field == "count"


def test_unknown_ids_raise_not_found_and_impossible_learning_a_learning_error(client: Client) -> None:
    with pytest.raises(NotFoundError) as err:
        client.model(999_999)
    assert err.value.field == "model_id" and err.value.status == 404
    with pytest.raises(NotFoundError):
        client.why(999_999)
    with pytest.raises(LearningError):
        client.learn("grasp_handle", "no_such_object")


def test_a_lost_answer_is_retried_with_the_same_key_and_stored_once(server: str) -> None:
    """The first answer to a write is dropped after the server committed it: the retry replays it."""
    seen: list[str] = []
    real = httpx.HTTPTransport()

    class LoseFirstAnswer(httpx.BaseTransport):
        def handle_request(self, request: httpx.Request) -> httpx.Response:
            response = real.handle_request(request)
            if request.method == "POST":
                seen.append(request.headers["idempotency-key"])
                if len(seen) == 1:
                    response.read()
                    raise httpx.ReadError("connection reset", request=request)
            return response

    records = grasp_experiences(5, seed=4)
    for r in records:
        r["robot_id"] = "lost_answer"
    with Client(server, transport=LoseFirstAnswer(), backoff_s=0.01) as c:
        ids = c.record(records)
    assert len(seen) == 2 and seen[0] == seen[1]
    stored = httpx.get(f"{server}/v1/experiences", params={"limit": 1000}).json()["experiences"]
    assert sorted(e["id"] for e in stored if e.get("robot_id") == "lost_answer") == sorted(ids)


def _serve(db: Path, port: int, log: Path) -> subprocess.Popen[bytes]:
    """``execplain serve`` in its own process group, so that SIGKILL reaches all of it."""
    env = dict(os.environ, EXECPLAIN_DATABASE_URL=f"sqlite:///{db}", EXECPLAIN_LOG_LEVEL="warning", PYTHONPATH=str(ROOT))
    env.pop("EXECPLAIN_API_KEY", None)
    with open(log, "a") as out:
        return subprocess.Popen(
            [sys.executable, "-m", "execplain.service.cli", "serve", "--port", str(port), "--workers", "1"],
            cwd=db.parent,
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )


def test_server_killed_and_restarted_mid_write_stores_nothing_twice(tmp_path: Path) -> None:
    db, log, port = tmp_path / "kill.db", tmp_path / "server.log", free_port()
    proc = _serve(db, port, log)
    acked: dict[str, tuple[int, ...]] = {}
    stop = threading.Event()
    failures: list[BaseException] = []

    def write() -> None:  # a robot recording batches; its client waits out the restart
        with Client(f"http://127.0.0.1:{port}", timeout=10, deadline_s=None, retries=120, backoff_s=0.05, max_backoff_s=0.5) as c:
            n = 0
            while not stop.is_set():
                records = grasp_experiences(100, seed=n)
                for i, r in enumerate(records):
                    r["robot_id"], r["seed"] = f"batch{n}", i
                try:
                    acked[f"batch{n}"] = c.record(records)
                except BaseException as exc:  # noqa: BLE001 - reported by the test
                    failures.append(exc)
                    return
                n += 1

    writer = threading.Thread(target=write, daemon=True)
    writer.start()  # its retries wait for the server to come up
    try:
        deadline = time.monotonic() + 60
        while not acked and time.monotonic() < deadline and not failures:
            time.sleep(0.05)
        time.sleep(0.3)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        before = len(acked)
        time.sleep(0.5)
        proc = _serve(db, port, log)
        deadline = time.monotonic() + 60
        while len(acked) < before + 2 and time.monotonic() < deadline and not failures:
            time.sleep(0.05)
        stop.set()
        writer.join(60)
    finally:
        stop.set()
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
    assert not failures, failures
    assert len(acked) >= before + 2  # writes went on through the restart
    with sqlite3.connect(db) as conn:
        stored: dict[str, list[int]] = {}
        for eid, key in conn.execute(
            "SELECT id, json_extract(record, '$.robot_id') FROM experiences "
            "WHERE json_extract(record, '$.robot_id') LIKE 'batch%' ORDER BY id"
        ):
            stored.setdefault(key, []).append(eid)
    assert set(stored) == set(acked)
    for key, ids in acked.items():
        assert stored[key] == list(ids)  # once each: exactly the acknowledged ids


# --- the retry policy, on a mock transport --------------------------------------------------


def _mock(answers: list, seen: list[httpx.Request]) -> httpx.MockTransport:
    def handler(request: httpx.Request) -> httpx.Response:
        seen.append(request)
        answer = answers.pop(0)
        if isinstance(answer, Exception):
            raise answer
        return answer

    return httpx.MockTransport(handler)


IDS = httpx.Response(201, json={"ids": [1], "extra_field_from_a_newer_server": True})


def test_connection_errors_and_5xx_are_retried_with_one_key_and_retry_after_is_honoured() -> None:
    seen: list[httpx.Request] = []
    waits: list[float] = []
    answers = [
        httpx.ConnectError("refused"),
        httpx.Response(503, headers={"Retry-After": "2"}, json={"detail": {"message": "busy"}}),
        httpx.Response(500, json={"detail": {"message": "internal"}}),
        IDS,
    ]
    with Client("http://x", transport=_mock(answers, seen), sleep=waits.append) as c:
        assert c.record({"action": "grasp_handle"}) == (1,)
    keys = {r.headers["idempotency-key"] for r in seen}
    assert len(seen) == 4 and len(keys) == 1
    assert waits[1] == 2.0 and all(0 < w <= 5 for w in waits)


def test_each_call_has_its_own_key_and_a_given_key_is_used() -> None:
    seen: list[httpx.Request] = []
    with Client("http://x", transport=_mock([IDS, IDS, IDS], seen)) as c:
        c.record({"a": 1})
        c.record({"a": 1})
        c.record({"a": 1}, idempotency_key="robot-7-episode-3")
    assert seen[0].headers["idempotency-key"] != seen[1].headers["idempotency-key"]
    assert seen[2].headers["idempotency-key"] == "robot-7-episode-3"


def test_attempts_are_bounded_and_4xx_is_not_retried() -> None:
    seen: list[httpx.Request] = []
    with Client("http://x", retries=2, transport=_mock([httpx.ReadTimeout("slow")] * 3, seen), sleep=lambda s: None) as c:
        with pytest.raises(ServiceError, match="after 3 attempts"):
            c.model(1)
    assert len(seen) == 3
    seen.clear()
    unauthorized = httpx.Response(
        401, json={"detail": {"message": "missing or wrong API key", "field": "X-API-Key", "code": "unauthorized"}}
    )
    with Client("http://x", transport=_mock([unauthorized], seen), sleep=lambda s: None) as c:
        with pytest.raises(AuthError) as err:
            c.learn("grasp_handle")
    assert len(seen) == 1 and err.value.field == "X-API-Key"


def test_listings_keep_a_next_cursor_and_ignore_unknown_fields() -> None:
    listing = {"models": [], "total": None, "next_cursor": "abc", "new": 1}
    with Client("http://x", transport=_mock([httpx.Response(200, json=listing)], [])) as c:
        page = c.models(limit=10)
    assert page == Page((), None, "abc")


def test_409_answers_raise_the_matching_core_errors() -> None:
    failed = httpx.Response(
        409, json={"detail": {"message": "no sample", "code": "sampling_failed", "by_literal": {"above": 3}, "candidates": 40}}
    )
    unlearned = httpx.Response(409, json={"detail": {"message": "mode long not learned", "field": "context", "code": "mode_not_learned"}})
    with Client("http://x", transport=_mock([failed, unlearned], [])) as c:
        with pytest.raises(SamplingError) as err:
            c.sample(1, {})
        assert err.value.by_literal == {"above": 3} and err.value.candidates == 40
        with pytest.raises(ModeNotLearnedError) as mode_err:
            c.explain(1, {}, {})
        assert mode_err.value.field == "context"
