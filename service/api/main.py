"""All routers of the API, included one by one into the app (a flat route table: nested
routers cost a matching pass per level on every request)."""
from __future__ import annotations

from fastapi import APIRouter, FastAPI

from .deps import ReadAccess
from .routes import actions, experiences, health, jobs, models, reasoning, samples, sim

API_ROUTERS: tuple[APIRouter, ...] = tuple(m.router for m in (actions, experiences, models, reasoning, samples, sim, jobs))
health_router = health.router


def include_routers(app: FastAPI, read_guard: bool = True) -> None:
    """/health open to all; every /v1 route behind the read-key guard when reads need the key
    (an unused guard would still cost a dependency per request)."""
    app.include_router(health_router)
    for router in API_ROUTERS:
        app.include_router(router, dependencies=[ReadAccess] if read_guard else [])
