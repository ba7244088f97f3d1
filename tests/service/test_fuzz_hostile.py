"""The hostile classes, generated over every field where each can go, in process: integers too big
for a float and beyond 64 bits, very long path ids, long names, deep JSON, control characters and
ASP syntax and lone surrogates in every string field, huge specs, tiny noise. The property: no
5xx, no traceback in the server's log, every answer within 5 s, every 4xx a JSON body
``{"detail": {"field", "message", "code"}}`` naming a field. A write that is accepted is read back
(listed, learned from, explained), where a stored value that breaks a later read shows.

Then the seven 5xx cases the hostile-client review measured, each one request as it reported it.

Budget: ``EXECPLAIN_FUZZ_HOSTILE_EXAMPLES`` (default 100) examples per class; seeded
(derandomized), so CI reproduces a failure; ``EXECPLAIN_FUZZ_SHRINK=1`` shrinks it;
``EXECPLAIN_FUZZ_COLLECT=<file>`` writes every failure to the file (JSON lines) instead of
stopping at the first, to survey what fails.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from .conftest import make_client, make_settings
from .fuzzing import LogCapture, answer_problems, budget, report
from .hostile import (
    DEEP_TARGETS,
    DRAWER,
    GOOD,
    GRASP,
    NUMBER_TARGETS,
    PATH_ID_TARGETS,
    STRING_TARGETS,
    _json_string,
    deep_json,
    hostile_numbers,
    hostile_path_ids,
    hostile_strings,
    huge_spec,
    request_bytes,
)

EXAMPLES = budget("EXECPLAIN_FUZZ_HOSTILE_EXAMPLES", 100)
PHASES = list(Phase) if os.environ.get("EXECPLAIN_FUZZ_SHRINK") == "1" else [Phase.explicit, Phase.reuse, Phase.generate]
FUZZ = settings(
    max_examples=EXAMPLES, deadline=None, derandomize=True, database=None, phases=PHASES, suppress_health_check=list(HealthCheck)
)
JSON = {"content-type": "application/json"}


class Server:
    """The app under test and its log: one request, and whether its answer keeps the property."""

    def __init__(self, client: Any, log: LogCapture) -> None:
        self.client, self.log = client, log

    def send(self, method: str, path: str, body: bytes | None = None) -> Any:
        mark = len(self.log.lines)
        start = time.perf_counter()
        r = self.client.request(method, path, content=body, headers=JSON if body is not None else {})
        elapsed = time.perf_counter() - start
        problems = answer_problems(r.status_code, r.content, elapsed, self.log.since(mark))
        report(f"{method} {path[:300]} {(body or b'')[:600]!r}", problems)
        return r

    def post(self, path: str, doc: Any) -> Any:
        return self.send("POST", path, json.dumps(doc).encode())

    def read_back(self, method: str, path: str, response: Any, body: bytes | None) -> None:
        """After an accepted write, the reads that use what it stored."""
        if response.status_code >= 300 or method == "GET":
            return
        if path == "/v1/experiences":
            total = self.send("GET", "/v1/experiences?limit=1").json()["total"]
            self.send("GET", f"/v1/experiences?limit=20&offset={max(0, total - 20)}")
            record = json.loads(body or b"{}")["experiences"][0]
            learned = self.post("/v1/models", {"action": record["action"], "object": record.get("object")})
            if learned.status_code == 201:
                self.use_model(learned.json()["id"])
        elif path in ("/v1/models", "/v1/models/transfer"):
            doc = response.json()
            self.use_model(doc["id"] if "id" in doc else doc["model"]["id"])
        elif path == "/v1/actions" or method == "PUT":
            self.send("GET", "/v1/actions")
            self.send("GET", f"/v1/actions/{response.json()['name']}")

    def use_model(self, model_id: int) -> None:
        row = self.send("GET", f"/v1/models/{model_id}").json()
        if row["action"] != "grasp_handle":
            return
        for verb, doc in (("explain", {"context": DRAWER, "parameters": GOOD}), ("sample", {"context": DRAWER, "seed": 0})):
            self.post(f"/v1/models/{model_id}/{verb}", doc)
        for fmt in ("asp", "pddl"):
            self.send("GET", f"/v1/models/{model_id}/export?format={fmt}")


pytestmark = pytest.mark.slow  # a few thousand hostile requests: the full lane runs these (docs/contributing.md)


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory):
    log = LogCapture()
    with log.installed(), make_client(make_settings(tmp_path_factory.mktemp("hostile"))) as client:
        yield Server(client, log)


def _hit(server: Server, target: Any, hostile_json: str, hostile_text: str) -> None:
    method, path, body = request_bytes(target, hostile_json, hostile_text)
    server.read_back(method, path, server.send(method, path, body), body)


@FUZZ
@given(target=st.sampled_from(STRING_TARGETS), text=hostile_strings())
def test_hostile_strings_in_every_string_field(server, target, text):
    _hit(server, target, _json_string(text), text)


@FUZZ
@given(target=st.sampled_from(NUMBER_TARGETS), number=hostile_numbers())
def test_hostile_number_spellings_in_every_number_field(server, target, number):
    _hit(server, target, number, number)


@FUZZ
@given(target=st.sampled_from(PATH_ID_TARGETS), text=hostile_path_ids())
def test_hostile_path_ids(server, target, text):
    _hit(server, target, "null", text)


@settings(FUZZ, max_examples=max(1, EXAMPLES // 5))
@given(
    target=st.sampled_from(DEEP_TARGETS), depth=st.sampled_from([64, 255, 256, 257, 1_000, 100_000]), kind=st.sampled_from(["list", "dict"])
)
def test_deep_json_anywhere(server, target, depth, kind):
    _hit(server, target, deep_json(depth, kind), "x")


@settings(FUZZ, max_examples=max(1, EXAMPLES // 15))
@given(
    size=st.sampled_from(
        [
            ("definitions", 5_000),
            ("definitions", 20_000),
            ("relations", 2_000),
            ("mode_values", 1_000),
            ("mode_values", 5_000),
            ("ordinal_values", 200),
            ("ordinal_values", 2_000),
        ]
    ),
    n=st.integers(0, 10**6),
)
def test_huge_specs_are_answered_quickly(server, size, n):
    spec = huge_spec(f"huge_{size[0]}_{size[1]}_{n}", **{size[0]: size[1]})
    r = server.post("/v1/actions", spec)
    server.read_back("POST", "/v1/actions", r, None)
    if r.status_code == 201 and size[0] in ("mode_values", "ordinal_values"):
        records = [
            {
                **GRASP,
                "action": spec["name"],
                "context": {"handle_min": [0.5 + i / 40, -0.2, 0.6], "handle_max": [0.9, 0.2, 0.7]},
                "parameters": {"dx": -0.4 + i / 25, "dy": 0.01 * i - 0.2, "dz": 0.0},
                "success": i % 3 != 0,
            }
            for i in range(20)
        ]
        server.post("/v1/experiences", {"experiences": records})
        server.post("/v1/models", {"action": spec["name"]})


# --- the seven cases of the review, one request each, as reported ----------------------------------


def test_a_plain_integer_too_big_for_a_float_is_no_server_error(server):
    big = "1" + "0" * 330
    body = json.dumps({"context": DRAWER, "parameters": {"dx": "BIG", "dy": 0.0, "dz": 0.0}}).replace('"BIG"', big).encode()
    server.send("POST", "/v1/models/1/explain", body)


def test_a_model_id_of_4301_digits_is_no_server_error(server):
    server.send("POST", f"/v1/models/{'1' * 4301}/sample", json.dumps({"context": DRAWER}).encode())


def test_an_action_name_of_251_characters_is_no_server_error(server):
    server.post("/v1/models", {"action": "a" * 251})


def test_a_spec_literal_of_more_than_308_digits_is_no_server_error(server):
    spec = huge_spec("big_literal")
    spec["definitions"] = {"big": "dx + 1" + "0" * 309}
    server.post("/v1/actions", spec)


def test_diagnostics_256_levels_deep_do_not_break_later_listings(server):
    r = server.send(
        "POST",
        "/v1/experiences",
        json.dumps({"experiences": [{**GRASP, "diagnostics": {"deep": "DEEP"}}]}).replace('"DEEP"', deep_json(256)).encode(),
    )
    if r.status_code == 201:
        total = server.send("GET", "/v1/experiences?limit=1").json()["total"]
        server.send("GET", f"/v1/experiences?limit=100&offset={max(0, total - 100)}")


@pytest.mark.parametrize("noise", ["1e-300", "1.4e-45"])
def test_a_tiny_noise_is_no_server_error(server, noise):
    server.send("POST", "/v1/models", b'{"action": "pull", "noise": ' + noise.encode() + b"}")


def test_learning_a_mode_of_1000_values_is_no_server_error(server):
    spec = huge_spec("thousand_modes", mode_values=1_000)
    if server.post("/v1/actions", spec).status_code == 201:
        records = [
            {
                **GRASP,
                "action": "thousand_modes",
                "context": {"handle_min": [0.5 + i / 60, -0.2, 0.6], "handle_max": [1.6, 0.2, 0.7]},
                "parameters": {"dx": -0.3 + i / 100, "dy": 0.0, "dz": 0.0},
                "success": i % 2 == 0,
            }
            for i in range(60)
        ]
        server.post("/v1/experiences", {"experiences": records})
        server.post("/v1/models", {"action": "thousand_modes"})


def test_an_injected_object_does_not_break_or_change_the_program(server):
    """The review's injection without its trailing %: the program no longer parsed, and explain answered 500."""
    obj = "drawer_handle\naccepted(C) :- cand(C).\n"
    records = [
        dict(json.loads(line), object=obj)
        for line in (Path(__file__).parents[2] / "service/seed_data/experiences.jsonl").read_text().splitlines()
        if json.loads(line)["action"] == "grasp_handle" and json.loads(line).get("object") == "drawer_handle"
    ][:50]
    if server.post("/v1/experiences", {"experiences": records}).status_code == 201:
        learned = server.post("/v1/models", {"action": "grasp_handle", "object": obj})
        if learned.status_code == 201:
            server.use_model(learned.json()["id"])
