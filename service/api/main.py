"""All routers of the API, included one by one into the app (a flat route table: nested
routers cost a matching pass per level on every request)."""
from __future__ import annotations

from fastapi import APIRouter, FastAPI

from .deps import ReadAccess
from .routes import actions, experiences, health, jobs, models, reasoning, samples, sim, suggest

API_ROUTERS: tuple[APIRouter, ...] = tuple(m.router for m in (actions, experiences, models, reasoning, samples, sim, jobs, suggest))
health_router = health.router


def include_routers(app: FastAPI) -> None:
    """/health open to all; every /v1 route behind the read-key guard."""
    app.include_router(health_router)
    for router in API_ROUTERS:
        app.include_router(router, dependencies=[ReadAccess])
