"""An OpenAPI-driven fuzz run (schemathesis) over every operation of the API, in process: no 5xx,
no answer over 5 s, no traceback (or ERROR record) in the server's log, and every 4xx a JSON body
``{"detail": {"field", "message", "code"}}``.

Budget (CI runs the defaults, seeded, so a failure reproduces):
- ``EXECPLAIN_FUZZ_EXAMPLES`` (default 190): examples per operation, positive and negative modes
  together; with 26 operations this is over 5,000 requests (the last test checks the count).
- ``EXECPLAIN_FUZZ_EXPERIMENT_EXAMPLES`` (default 12): valid bodies for ``POST /v1/sim/experiments``.
  A valid body starts a background job, so positive bodies are made tiny (at most 2 training and
  1 evaluation episode) and few; its negative mode runs at the full budget.
- ``EXECPLAIN_FUZZ_STATEFUL_STEPS`` (default 200): schemathesis's state machine over the links it
  infers (model ids from POST /v1/models into /sample, /explain, ...), experiments left out.

Raise them for a longer local run, e.g. ``EXECPLAIN_FUZZ_EXAMPLES=2000``. ``EXECPLAIN_FUZZ_SHRINK=1``
shrinks a failure (minutes); ``EXECPLAIN_FUZZ_COLLECT=<file>`` writes every failure to the file (JSON
lines) instead of stopping at the first, to survey what fails.
"""

from __future__ import annotations

import collections
import os
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import schemathesis
from hypothesis import HealthCheck, Phase, settings
from hypothesis.stateful import run_state_machine_as_test
from schemathesis import GenerationMode

from execplain.service.app import openapi_document

from .conftest import make_client, make_settings
from .fuzzing import LogCapture, answer_problems, budget, report

EXAMPLES = budget("EXECPLAIN_FUZZ_EXAMPLES", 190)
EXPERIMENT_EXAMPLES = budget("EXECPLAIN_FUZZ_EXPERIMENT_EXAMPLES", 12)
STATEFUL_STEPS = budget("EXECPLAIN_FUZZ_STATEFUL_STEPS", 200)
MIN_REQUESTS = 5_000  # what CI must send at the default budget
EXPERIMENTS = "/v1/sim/experiments"

pytestmark = pytest.mark.slow  # over 5,000 requests: the full lane (CI) runs it
# the cases come from the served OpenAPI document, built without a database or a thread; the app
# they are sent to (tables, seed data, lifespan) starts in the module fixture below
DOCUMENT = openapi_document(make_settings(Path(tempfile.gettempdir())))
_log = LogCapture()
SENT: collections.Counter[str] = collections.Counter()  # requests per operation label
SERVED: list[Any] = []  # the app the module fixture started


def _schema(**config: Any) -> Any:
    schema = schemathesis.openapi.from_dict(DOCUMENT)
    schema.location = "/openapi.json"  # where the app serves it: requests go to the app's root
    schema.config.generation.update(deterministic=True, **config)
    return schema


BOTH = [GenerationMode.POSITIVE, GenerationMode.NEGATIVE]
schema = _schema(modes=BOTH, max_examples=EXAMPLES).exclude(path=EXPERIMENTS)
experiments_negative = _schema(modes=[GenerationMode.NEGATIVE], max_examples=EXAMPLES).include(path=EXPERIMENTS)
experiments_positive = _schema(modes=[GenerationMode.POSITIVE], max_examples=EXPERIMENT_EXAMPLES).include(path=EXPERIMENTS)
stateful = _schema(modes=BOTH).exclude(path=EXPERIMENTS)
# shrinking a failure costs minutes; CI reports the failing example as found (EXECPLAIN_FUZZ_SHRINK=1 shrinks it)
PHASES = list(Phase) if os.environ.get("EXECPLAIN_FUZZ_SHRINK") == "1" else [Phase.explicit, Phase.reuse, Phase.generate]
SETTINGS = dict(deadline=None, suppress_health_check=list(HealthCheck), derandomize=True, database=None, print_blob=True, phases=PHASES)


@pytest.fixture(scope="module", autouse=True)
def _server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """One app for the module (its lifespan: tables and seed data), the one every schema sends to."""
    with make_client(make_settings(tmp_path_factory.mktemp("fuzz"))) as client, _log.installed():
        SERVED.append(client.app)
        yield
        SERVED.clear()


def _send(case: Any, **kwargs: Any) -> Any:
    """``case.call`` into the served app (each parametrized case holds its own copy of the schema)."""
    case.operation.schema.app = case.operation.app = SERVED[0]
    return case.call(**kwargs)


def _tiny(case: Any) -> None:
    """A valid experiment body made cheap: a job of at most 2 training and 1 evaluation episodes."""
    if case.meta is not None and case.meta.generation.mode == GenerationMode.POSITIVE and isinstance(case.body, dict):
        case.body["n_train"] = min(int(case.body.get("n_train", 2)), 2)
        case.body["n_eval"] = min(int(case.body.get("n_eval", 1)), 1)


def _check(response: Any, case: Any, elapsed_s: float, mark: int) -> None:
    problems = answer_problems(response.status_code, response.content, elapsed_s, _log.since(mark))
    report(f"{case.operation.label}: {case.as_curl_command()}", problems)


def _call_and_check(case: Any) -> None:
    mark = len(_log.lines)
    start = time.perf_counter()
    response = _send(case)
    SENT[case.operation.label] += 1
    _check(response, case, time.perf_counter() - start, mark)


@schema.parametrize()
@settings(max_examples=EXAMPLES, **SETTINGS)
def test_no_generated_request_gets_a_server_error(case):
    _call_and_check(case)


@experiments_negative.parametrize()
@settings(max_examples=EXAMPLES, **SETTINGS)
def test_no_invalid_experiment_request_gets_a_server_error(case):
    _call_and_check(case)


@experiments_positive.parametrize()
@settings(max_examples=EXPERIMENT_EXAMPLES, **SETTINGS)
def test_tiny_valid_experiments_get_no_server_error(case):
    _tiny(case)
    _call_and_check(case)


class _Checked(stateful.as_state_machine()):  # type: ignore[misc]
    def call(self, case: Any, **kwargs: Any) -> Any:
        mark = len(_log.lines)
        start = time.perf_counter()
        response = _send(case, **kwargs)
        SENT["stateful " + case.operation.label] += 1
        _check(response, case, time.perf_counter() - start, mark)
        return response

    def validate_response(self, response: Any, case: Any, **kwargs: Any) -> None:
        pass  # _check above is the property; the schema's own conformance checks are not this suite's


def test_linked_sequences_get_no_server_error():
    """Chains along the links schemathesis infers (a created model's id into its verbs, ...)."""
    run_state_machine_as_test(_Checked, settings=settings(max_examples=max(1, STATEFUL_STEPS // 10), stateful_step_count=10, **SETTINGS))


def test_the_run_sent_enough_requests():
    """At the default budget, at least 5,000 requests over every operation (when the whole module ran)."""
    operations = {op.ok().label for op in schemathesis.openapi.from_dict(DOCUMENT).get_all_operations()}
    single = {label for label in SENT if not label.startswith("stateful ")}
    if single != operations:
        pytest.skip(f"only part of the module ran ({len(single)} of {len(operations)} operations)")
    total = sum(SENT.values())
    print(f"fuzz requests: {total} over {len(single)} operations ({dict(SENT)})")
    if EXAMPLES >= 190:
        assert total >= MIN_REQUESTS, dict(SENT)
