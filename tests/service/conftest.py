"""One TestClient over an app whose database is a temporary SQLite file (seeded as on first start)."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from execplain.service.api.fast_routes import _ShortPath
from execplain.service.app import create_app
from execplain.service.settings import Settings
from execplain.service.store.seed import default_seed_dir
from tests.synthetic import grasp_experiences, pull_experiences

warnings.filterwarnings("ignore", message=".*httpx.*", category=DeprecationWarning)

# The service's tests seed the floating world's shipped models (seed_data/floating): these numbers
# are theirs (the floating robot's estimated drawer box, 12-14 cm too deep, and grasps in front of it).
FLOATING_SEED = default_seed_dir() / "floating"
DRAWER_CONTEXT = {
    "handle_min": [0.71, -0.21, 0.58],
    "handle_max": [0.89, 0.18, 0.69],
}  # as the floating world's robot estimates a drawer handle
GOOD_GRASP = {"dx": -0.12, "dy": 0.0, "dz": 0.0}
BAD_GRASP = {"dx": 0.3, "dy": 0.0, "dz": 0.0}


def make_settings(tmp_path: Path, **overrides: Any) -> Settings:
    """An app on a temporary SQLite file, seeded with the floating world's models (``seed_dir=None``: the default world's)."""
    values: dict[str, Any] = {
        "database_url": f"sqlite:///{tmp_path / 'execplain.db'}",
        "api_key": None,
        "seed_on_start": True,
        "seed_dir": str(FLOATING_SEED),
    }
    values.update(overrides)
    return Settings(**values)


def make_client(settings: Settings) -> Any:
    return TestClient(create_app(settings), raise_server_exceptions=False)


@pytest.fixture
def settings(tmp_path: Path) -> Settings:
    return make_settings(tmp_path)


@pytest.fixture
def client(settings: Settings) -> Iterator[Any]:
    with make_client(settings) as c:
        yield c


@pytest.fixture(scope="session")
def drawer_records() -> list[dict[str, Any]]:
    return grasp_experiences(80, seed=21)


@pytest.fixture(scope="session")
def pull_records() -> list[dict[str, Any]]:
    return pull_experiences(120, seed=22)


@pytest.fixture(scope="module")
def shared_client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    """A client reused by a module's read-mostly tests (model 1 is the seeded drawer model)."""
    with make_client(make_settings(tmp_path_factory.mktemp("shared"))) as c:
        yield c


def seeded_model_id(client: Any, object_name: str) -> int:
    models = client.get("/v1/models", params={"object": object_name}).json()["models"]
    return int(models[0]["id"])


@pytest.fixture(scope="module")
def short_and_plain_apps(tmp_path_factory):
    """Two test clients: an app with the short paths and one without (FastAPI's routes answer everything)."""
    fast_app = create_app(make_settings(tmp_path_factory.mktemp("fast")))
    plain_app = create_app(make_settings(tmp_path_factory.mktemp("plain")))
    plain_app.router.routes[:] = [r for r in plain_app.router.routes if not isinstance(getattr(r, "endpoint", None), _ShortPath)]
    with TestClient(fast_app, raise_server_exceptions=False) as fast, TestClient(plain_app, raise_server_exceptions=False) as plain:
        yield fast, plain
