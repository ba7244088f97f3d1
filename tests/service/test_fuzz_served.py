"""A few hundred hostile requests to a real ``execplain serve --workers 2`` (uvicorn), where what the
in-process app hides shows: a connection dropped after a 500, a worker that dies, a traceback
written by another process. The same property as tests/service/test_fuzz_hostile.py, and at the
end the server's whole log holds no traceback.

Budget: ``EXECPLAIN_FUZZ_SERVED_EXAMPLES`` (default 40) examples per class (four classes, about 200
requests with the read-backs); seeded.
"""

from __future__ import annotations

import time
from typing import Any

import httpx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.serving import running_server

from .fuzzing import answer_problems, budget, report, traceback_lines

pytestmark = pytest.mark.slow  # a real server: the full lane runs these (docs/contributing.md)
from .hostile import (
    DEEP_TARGETS,
    NUMBER_TARGETS,
    PATH_ID_TARGETS,
    STRING_TARGETS,
    _json_string,
    deep_json,
    hostile_numbers,
    hostile_path_ids,
    hostile_strings,
    request_bytes,
)
from .test_fuzz_hostile import PHASES, Server

EXAMPLES = budget("EXECPLAIN_FUZZ_SERVED_EXAMPLES", 40)
SERVED = settings(
    max_examples=EXAMPLES, deadline=None, derandomize=True, database=None, phases=PHASES, suppress_health_check=list(HealthCheck)
)
JSON = {"content-type": "application/json"}


class ServedServer(Server):
    """Requests over HTTP; the log is the server's file, read from where the last request left it."""

    def __init__(self, client: httpx.Client, log_path: Any) -> None:
        self.client, self.log_path, self._offset = client, log_path, 0

    def _new_log(self) -> str:
        with open(self.log_path, "rb") as fh:
            fh.seek(self._offset)
            text = fh.read()
        self._offset += len(text)
        return text.decode("utf-8", "replace")

    def send(self, method: str, path: str, body: bytes | None = None) -> Any:
        self._new_log()
        start = time.perf_counter()
        request = f"{method} {path[:300]} {(body or b'')[:600]!r}"
        try:
            r = self.client.request(method, path, content=body, headers=JSON if body is not None else {})
        except httpx.TransportError as exc:  # the server dropped the connection, or stopped answering
            report(request, [f"no answer: {type(exc).__name__}: {exc}"])
            return httpx.Response(599)
        elapsed = time.perf_counter() - start
        time.sleep(0.06)  # the server's log writer flushes every 50 ms
        report(request, answer_problems(r.status_code, r.content, elapsed, self._new_log()))
        return r


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory):
    folder = tmp_path_factory.mktemp("served-fuzz")
    log = folder / "server.log"
    with running_server(folder / "served.db", log, args=("--workers", "2")) as url, httpx.Client(base_url=url, timeout=30) as client:
        yield ServedServer(client, log)
    tb = traceback_lines(log.read_text(errors="replace"))
    assert tb is None, f"traceback in the served log:\n{tb}"


def _hit(server: ServedServer, target: Any, hostile_json: str, hostile_text: str) -> None:
    method, path, body = request_bytes(target, hostile_json, hostile_text)
    server.read_back(method, path, server.send(method, path, body), body)


@pytest.mark.slow
@SERVED
@given(target=st.sampled_from(STRING_TARGETS), text=hostile_strings())
def test_served_hostile_strings(served, target, text):
    _hit(served, target, _json_string(text), text)


@pytest.mark.slow
@SERVED
@given(target=st.sampled_from(NUMBER_TARGETS), number=hostile_numbers())
def test_served_hostile_numbers(served, target, number):
    _hit(served, target, number, number)


@pytest.mark.slow
@SERVED
@given(target=st.sampled_from(PATH_ID_TARGETS), text=hostile_path_ids())
def test_served_hostile_path_ids(served, target, text):
    _hit(served, target, "null", text)


@pytest.mark.slow
@settings(SERVED, max_examples=max(1, EXAMPLES // 3))
@given(target=st.sampled_from(DEEP_TARGETS), depth=st.sampled_from([256, 1_000, 100_000]), kind=st.sampled_from(["list", "dict"]))
def test_served_deep_json(served, target, depth, kind):
    _hit(served, target, deep_json(depth, kind), "x")


@pytest.mark.slow
def test_served_connection_survives_a_server_error(served):
    """After an answer that was a 500 in the review (a 330-digit integer), the next request on the same client is answered."""
    served.send(
        "POST",
        "/v1/models/1/explain",
        b'{"context": {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}, '
        b'"parameters": {"dx": 1' + b"0" * 330 + b', "dy": 0.0, "dz": 0.0}}',
    )
    assert served.client.get("/health").status_code == 200
