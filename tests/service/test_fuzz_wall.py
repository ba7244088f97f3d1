"""The service's second wall, class by class, against a real ``execplain serve --workers 1``
(uvicorn with execplain's h11 protocol): request heads too large, with too many fields or repeated
security headers, late or idle; cursors and path ids in other spellings; HEAD on every GET route;
charsets, codings, experience times and severities a robot should not send; expressions with
control or compatibility characters, and specs over the expression budget. The property of
tests/service/test_fuzz_hostile.py holds for every answer (no 5xx, a JSON error naming its
field, no traceback in the log), plus each class's own refusal; at the end the one worker's log
holds an access line for the requests.

Budget: ``EXECPLAIN_FUZZ_WALL_EXAMPLES`` (default 25) examples per class; seeded. The head
deadline and keep-alive are set to 1 s here (the defaults are 10 s and 5 s).
"""

from __future__ import annotations

import json
import socket
import time
from collections.abc import Iterator
from datetime import datetime
from typing import Any

import httpx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from execplain.rules.spec_check import SPEC_LIMITS
from execplain.service.api.connection import SINGLE_HEADERS
from tests.serving import running_server

from .fuzzing import answer_problems, budget, report, traceback_lines
from .hostile import DRAWER, GOOD, GRASP, huge_spec

pytestmark = pytest.mark.slow  # a real server: the full lane runs these (docs/contributing.md)

EXAMPLES = budget("EXECPLAIN_FUZZ_WALL_EXAMPLES", 25)
WALL = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck))
HEAD_TIMEOUT_S = KEEP_ALIVE_S = 1
JSON = {"content-type": "application/json"}


class Wall:
    """The served app: requests with the hostile property checked, and raw sockets for heads."""

    def __init__(self, url: str, log_path: Any) -> None:
        self.url, self.log_path, self._offset = url, log_path, 0
        self.port = int(url.rsplit(":", 1)[1])
        self.client = httpx.Client(base_url=url, timeout=30)

    def _new_log(self) -> str:
        with open(self.log_path, "rb") as fh:
            fh.seek(self._offset)
            text = fh.read()
        self._offset += len(text)
        return text.decode("utf-8", "replace")

    def send(self, method: str, path: str, body: bytes | None = None, headers: Any = None, *, need_field: bool = True) -> httpx.Response:
        self._new_log()
        start = time.perf_counter()
        r = self.client.request(method, path, content=body, headers=headers if headers is not None else (JSON if body else {}))
        elapsed = time.perf_counter() - start
        time.sleep(0.06)  # the server's log writer flushes every 50 ms
        report(
            f"{method} {path[:200]} {(body or b'')[:300]!r}",
            answer_problems(r.status_code, r.content, elapsed, self._new_log(), need_field=need_field),
        )
        return r

    def refused(self, r: httpx.Response, status: int, field: str) -> None:
        assert r.status_code == status and r.json()["detail"]["field"] == field, r.text

    def raw(self, data: bytes, wait_s: float = 10.0) -> tuple[bytes, float]:
        """Send ``data`` on a fresh connection; what came back until the server closed it, and when."""
        with socket.create_connection(("127.0.0.1", self.port)) as s:
            try:
                s.sendall(data)
            except OSError:  # the server closed while we were still sending: the answer is in the buffer
                pass
            s.settimeout(wait_s)
            start, got = time.perf_counter(), b""
            try:
                while chunk := s.recv(65536):
                    got += chunk
            except (TimeoutError, ConnectionResetError):
                pass
            return got, time.perf_counter() - start


@pytest.fixture(scope="module")
def wall(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Wall]:
    folder = tmp_path_factory.mktemp("wall")
    log = folder / "server.log"
    env = {"EXECPLAIN_HEADER_TIMEOUT_S": str(HEAD_TIMEOUT_S), "EXECPLAIN_KEEP_ALIVE_S": str(KEEP_ALIVE_S)}
    with running_server(folder / "wall.db", log, args=("--workers", "1"), **env) as url:
        w = Wall(url, log)
        yield w
        w.client.close()
    text = log.read_text(errors="replace")
    assert traceback_lines(text) is None, traceback_lines(text)
    assert text.count("execplain.access") >= 1  # one worker logs its requests too


# --- request heads ------------------------------------------------------------------------------


@WALL
@given(size=st.sampled_from([17 * 1024, 64 * 1024, 1 << 20, 8 << 20]), where=st.sampled_from(["value", "name", "target"]))
def test_an_oversized_request_head_is_refused_and_closed(wall, size, where):
    filler = b"a" * size
    head = {
        "value": b"GET /health HTTP/1.1\r\nHost: x\r\nX-Big: " + filler + b"\r\n\r\n",
        "name": b"GET /health HTTP/1.1\r\nHost: x\r\nX-" + filler + b": 1\r\n\r\n",
        "target": b"GET /health?" + filler + b" HTTP/1.1\r\nHost: x\r\n\r\n",
    }[where]
    got, _ = wall.raw(head)
    assert got.startswith((b"HTTP/1.1 400", b"HTTP/1.1 431")) or got == b"", got[:80]
    assert wall.client.get("/health").status_code == 200


@WALL
@given(count=st.integers(101, 1000))
def test_more_than_a_hundred_header_fields_are_431(wall, count):
    r = wall.send("GET", "/v1/models", headers=[(f"x-h{i}", "v") for i in range(count)])
    wall.refused(r, 431, "headers")


@WALL
@given(
    name=st.sampled_from(sorted(n.decode() for n in SINGLE_HEADERS if n not in (b"content-length", b"transfer-encoding", b"host"))),
    times=st.integers(2, 5),
)
def test_a_repeated_security_header_is_refused_naming_it(wall, name, times):
    values = {"content-type": "application/json", "content-encoding": "identity"}
    headers = [("content-type", "application/json")] if name != "content-type" else []
    headers += [(name, values.get(name, f"v{i}")) for i in range(times)]
    r = wall.send("POST", "/v1/experiences", json.dumps({"experiences": [GRASP]}).encode(), headers=headers)
    wall.refused(r, 422, SINGLE_HEADERS[name.encode()])


@pytest.mark.parametrize("head", [b"", b"GET /health HTTP/1.1\r\n", b"GET /health HTTP/1.1\r\nHost: x\r\nX-Slow: 1"])
def test_a_late_request_head_is_closed_after_the_head_deadline(wall, head):
    got, waited = wall.raw(head, wait_s=HEAD_TIMEOUT_S + 10)
    assert got.startswith(b"HTTP/1.1 408"), got[:80]
    assert waited < HEAD_TIMEOUT_S + 10  # closed by the server, not by our wait


def test_an_idle_keep_alive_connection_is_closed_after_the_keep_alive_time(wall):
    got, waited = wall.raw(b"GET /health HTTP/1.1\r\nHost: x\r\n\r\n", wait_s=KEEP_ALIVE_S + 10)
    assert got.startswith(b"HTTP/1.1 200") and waited < KEEP_ALIVE_S + 10


@WALL
@given(coding=st.sampled_from(["gzip, chunked", "chunked, gzip", "gzip", "identity", "chunked;q=1", "x"]))
def test_transfer_codings_other_than_chunked_are_refused(wall, coding):
    got, _ = wall.raw(
        b"POST /v1/experiences HTTP/1.1\r\nHost: x\r\ncontent-type: application/json\r\nTransfer-Encoding: "
        + coding.encode()
        + b"\r\n\r\n0\r\n\r\n"
    )
    assert got.split(b" ", 2)[1][:1] == b"4", got[:80]


# --- what the request line and body carry -------------------------------------------------------


@WALL
@given(value=st.one_of(st.integers(2**63, 10**19 - 1), st.integers(0, 2**63 - 1)))
def test_a_cursor_beyond_64_bits_is_422_naming_cursor(wall, value):
    for listing in ("/v1/experiences", "/v1/models"):
        r = wall.send("GET", f"{listing}?cursor={value}")
        if value > 2**63 - 1:
            wall.refused(r, 422, "cursor")
        else:
            assert r.status_code == 200


SPELLINGS = st.sampled_from(["01", "001", "+1", "1_0", "%201", "1%20", "0x1", "1.0", "1e0", "%D9%A1", "-0", "00"])


@WALL
@given(spelling=SPELLINGS, route=st.sampled_from(["/v1/models/{}", "/v1/models/{}/rules", "/v1/samples/{}/why", "/v1/models/{}/explain"]))
def test_path_ids_have_one_spelling(wall, spelling, route):
    path = route.format(spelling)
    body = json.dumps({"context": DRAWER, "parameters": GOOD}).encode() if path.endswith("explain") else None
    r = wall.send("POST" if body else "GET", path, body)
    wall.refused(r, 422, "sample_id" if "samples" in route else "model_id")


def test_the_idempotency_key_endpoint_has_one_spelling(wall):
    body = json.dumps({"context": DRAWER, "seed": 4}).encode()
    key = {"content-type": "application/json", "Idempotency-Key": "wall-canonical-1"}
    wall.refused(wall.send("POST", "/v1/models/01/sample", body, headers=key), 422, "model_id")
    first = wall.send("POST", "/v1/models/1/sample", body, headers=key)
    again = wall.send("POST", "/v1/models/1/sample", body, headers=key)
    assert first.status_code == again.status_code == 200 and again.headers.get("idempotent-replayed") == "true"
    assert first.json()["samples"] == again.json()["samples"]


def _get_paths(wall: Wall) -> list[str]:
    doc = wall.client.get("/openapi.json").json()
    subs = {"{model_id}": "1", "{sample_id}": "1", "{name}": "grasp_handle", "{job_id}": "nope", "{picture}": "training"}
    paths = []
    for path, ops in doc["paths"].items():
        if "get" in ops:
            for k, v in subs.items():
                path = path.replace(k, v)
            paths.append(path)
    return paths


def test_head_answers_wherever_get_does_with_the_same_status_and_no_body(wall):
    paths = [*_get_paths(wall), "/", "/docs", "/ui", "/openapi.json", "/ui/static/app.js"]
    assert len(paths) >= 20
    for path in paths:
        get = wall.client.get(path)
        head = wall.client.head(path)
        assert head.status_code == get.status_code, path
        assert head.content == b"", path


@WALL
@given(charset=st.sampled_from(["utf-16", "UTF-16LE", "latin-1", "iso-8859-1", "utf-32", "ascii", '"utf-16"', "cp1252", "x"]))
def test_charsets_other_than_utf8_are_415(wall, charset):
    r = wall.send(
        "POST",
        "/v1/experiences",
        json.dumps({"experiences": [GRASP]}).encode(),
        headers={"content-type": f"application/json; charset={charset}"},
    )
    wall.refused(r, 415, "content-type")


@WALL
@given(success=st.booleans(), severity=st.sampled_from(["none", "failure", "severe"]))
def test_severity_agrees_with_success(wall, success, severity):
    record = {**GRASP, "success": success, "severity": severity}
    r = wall.send("POST", "/v1/experiences", json.dumps({"experiences": [record]}).encode())
    if (severity == "none") == success:
        assert r.status_code == 201, r.text
    else:
        wall.refused(r, 422, "experiences[0].severity")


def _iso(text: str) -> bool:
    try:
        datetime.fromisoformat(text)
    except ValueError:
        return False
    return len(text) <= 40 and text.isascii() and text.isprintable()


@WALL
@given(
    time_=st.one_of(
        st.datetimes().map(lambda d: d.isoformat()),
        st.text(max_size=60),
        st.just("2026-01-01\n\x1b[31mFAKE LOG LINE"),
        st.just("2026-01-01T00:00:00Z" + " " * 30),
    )
)
def test_an_experience_time_is_an_iso_8601_timestamp(wall, time_):
    r = wall.send("POST", "/v1/experiences", json.dumps({"experiences": [{**GRASP, "time": time_}]}).encode())
    if _iso(time_):
        assert r.status_code == 201, r.text
    else:
        wall.refused(r, 422, "experiences[0].time")


FOREIGN = st.one_of(
    st.characters(categories=["Cc", "Cf", "Zl", "Zp", "Co"]),
    st.sampled_from(["\uff44", "\u2028", "\u00e9", "\u0131", "\ufb01", "\u2126", "\u00b2", "\u200b", "\x1b"]),
)


@WALL
@given(ch=FOREIGN, at=st.integers(0, 2))
def test_an_expression_with_a_control_or_compatibility_character_is_refused(wall, ch, at):
    spec = huge_spec(f"foreign_{ord(ch)}_{at}")
    spec["definitions"] = {"reach": ["d" + ch + "x", "dx + d" + ch + "y", "dx + dy" + ch][at]}
    r = wall.send("POST", "/v1/actions", json.dumps(spec).encode())
    wall.refused(r, 422, "definitions.reach")


def test_a_spec_over_the_expression_budget_is_422_naming_the_expression(wall):
    limit = SPEC_LIMITS["expression_nodes"]
    spec = huge_spec("over_budget")
    term = " + ".join(["dx * dy"] * 20)  # 158 syntax-tree nodes (ast.walk), 20 levels deep
    spec["definitions"] = {f"big{i}": term for i in range(limit // 158 + 1)}
    r = wall.send("POST", "/v1/actions", json.dumps(spec).encode())
    assert r.status_code == 422 and r.json()["detail"]["field"].startswith("definitions.big"), r.text
    assert str(limit) in r.json()["detail"]["message"]
