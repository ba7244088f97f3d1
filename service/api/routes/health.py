"""Liveness and what the database holds."""

from __future__ import annotations

from functools import lru_cache
from importlib.metadata import PackageNotFoundError, version

from fastapi import APIRouter, Request
from starlette.concurrency import run_in_threadpool

from ...schemas import Health
from ..responses import OrjsonResponse

router = APIRouter(tags=["health"])
__all__ = ["router", "package_version"]


@lru_cache(maxsize=1)
def package_version() -> str:
    """execplain's installed version (read once: importlib.metadata reads files)."""

    try:
        return version("execplain")
    except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
        return "unknown"


@router.get("/health", response_model=Health)
async def health(request: Request) -> OrjsonResponse:
    """Liveness: status ok, the version, the database backend and what it holds (counts at most
    EXECPLAIN_HEALTH_TTL_S old; at once after this worker's own writes)."""
    services = request.app.state.services  # not a dependency: FastAPI's dependency solving is most of this route's cost
    counts = services.counts.fresh() or await run_in_threadpool(services.counts.get)
    return OrjsonResponse(
        {
            "status": "ok",
            "version": package_version(),
            "database": services.db.engine.dialect.name,
            "models": counts[0],
            "experiences": counts[1],
        }
    )
