"""Liveness and what the database holds."""
from __future__ import annotations

from fastapi import APIRouter

from ...schemas import Health
from ...store import crud
from ...store.tables import ExperienceRow, ModelRow
from ..deps import ServicesDep, SessionDep

router = APIRouter(tags=["health"])


@router.get("/health", response_model=Health)
def health(services: ServicesDep, session: SessionDep) -> Health:
    """Liveness: status ok, the version, the database backend and what it holds."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        ver = version("execplain")
    except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
        ver = "unknown"
    return Health(status="ok", version=ver, database=services.db.engine.dialect.name,
                  models=crud.count_rows(session, ModelRow), experiences=crud.count_rows(session, ExperienceRow))
