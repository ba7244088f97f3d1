"""An OpenAPI-driven fuzz run (schemathesis) over the whole API: no request gets a 500.

Bounded: a few examples per operation (EXECPLAIN_FUZZ_EXAMPLES, default 25). Experiments are
left out (a valid body starts a long background job); single episodes are included.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.checks import not_a_server_error

from .conftest import make_client, make_settings

_tmp = Path(tempfile.mkdtemp(prefix="execplain-fuzz-"))
_client = make_client(make_settings(_tmp))
_client.__enter__()  # run the lifespan once: tables and seed data
schema = schemathesis.openapi.from_asgi("/openapi.json", _client.app).exclude(path="/v1/sim/experiments")
EXAMPLES = int(os.environ.get("EXECPLAIN_FUZZ_EXAMPLES", "25"))
schema.config.generation.update(modes=[schemathesis.GenerationMode.POSITIVE, schemathesis.GenerationMode.NEGATIVE],
                                max_examples=EXAMPLES, deterministic=True)


@pytest.fixture(scope="module", autouse=True)
def _close_client():
    yield
    _client.__exit__(None, None, None)


@schema.parametrize()
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True, database=None)
def test_no_input_gives_a_server_error(case):
    response = case.call()
    case.validate_response(response, checks=[not_a_server_error])
