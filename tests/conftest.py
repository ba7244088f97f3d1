"""Shared fixtures: models learned from the analytic teacher (seeded, session-scoped)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hypothesis import settings
from threadpoolctl import threadpool_limits

from execplain.reasoning.model import ExecutionModel, learn_model
from execplain.rules.spec import load_action, paper_action
from tests.synthetic import grasp_experiences, pull_experiences

# one BLAS thread per test process, as the app sets for itself: pytest-xdist's two workers with two
# threads each oversubscribe two cores (the fast lane took twice as long on -n 2)
threadpool_limits(limits=1)

_SLOW_MODULE = re.compile(r"^pytestmark = pytest\.mark\.slow\b", re.M)


# Property tests draw the same examples on every run and machine (no example database), so a
# failure in CI is the failure a developer reproduces; a test's own @settings still apply on top.
settings.register_profile("execplain", derandomize=True, database=None)
settings.load_profile("execplain")


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """The fast lane (``-m "not slow"``) does not import a module marked slow as a whole: every test
    in it would be deselected anyway, and collecting some costs seconds (the fuzz suites build
    their cases from the OpenAPI document at import)."""
    if config.getoption("markexpr") == "not slow" and collection_path.suffix == ".py" and collection_path.name.startswith("test_"):
        if _SLOW_MODULE.search(collection_path.read_text(encoding="utf-8")):
            return True
    return None


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--remake-golden",
        action="store_true",
        help="re-make the golden pins (tests marked golden) from this checkout before comparing; review the diff",
    )


@pytest.fixture(scope="session")
def remake_golden(request: pytest.FixtureRequest) -> bool:
    """Whether this run re-makes the golden pins (``pytest -m golden --remake-golden tests/core``)."""
    return bool(request.config.getoption("--remake-golden"))


@pytest.fixture(scope="session")
def grasp_spec():
    return load_action("grasp_handle")


@pytest.fixture(scope="session")
def pull_spec():
    return load_action("pull")


@pytest.fixture(scope="session")
def drawer_experiences():
    return grasp_experiences(120, seed=11)


@pytest.fixture(scope="session")
def drawer_model(grasp_spec, drawer_experiences) -> ExecutionModel:
    return learn_model(grasp_spec, drawer_experiences, "drawer_handle")


@pytest.fixture(scope="session")
def fridge_model(grasp_spec) -> ExecutionModel:
    return learn_model(grasp_spec, grasp_experiences(120, vertical=True, seed=12), "fridge_handle")


@pytest.fixture(scope="session")
def pull_experiences_set():
    return pull_experiences(160, seed=13)


@pytest.fixture(scope="session")
def pull_model(pull_spec, pull_experiences_set) -> ExecutionModel:
    return learn_model(pull_spec, pull_experiences_set, "cup")


@pytest.fixture(scope="session")
def paper_pull_model(pull_experiences_set) -> ExecutionModel:
    """The pull learned on the paper's own features (the duration itself, not its offset)."""
    return learn_model(paper_action("pull"), pull_experiences_set, "cup")


def drawer_context() -> dict:
    return {"handle_min": [0.70, -0.15, 0.69], "handle_max": [0.72, 0.15, 0.71]}


def pull_context(rx: float, edge: float = 0.6) -> dict:
    return {"object_position": [0.45 + rx, 0.0, 0.78], "goal_position": [0.45, 0.0, 0.78], "edge_distance": edge}
