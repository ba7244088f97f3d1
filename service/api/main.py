"""All routers of the API in one flat route table on the app: FastAPI (0.12x+) keeps an included
router as a branch whose routes it re-derives and matches on every request, a cost per router."""

from __future__ import annotations

from fastapi import APIRouter, FastAPI

from .deps import ReadAccess
from .fast_routes import install_fast_routes
from .routes import actions, auth, experiences, health, jobs, models, plots, reasoning, samples, sim, suggest, transfer, ui

# the hot routes first: a request is matched against the table in order (no two paths overlap)
API_ROUTERS: tuple[APIRouter, ...] = tuple(
    m.router for m in (reasoning, experiences, transfer, models, samples, plots, actions, sim, jobs, suggest, auth)
)
health_router = health.router
ui_router = ui.router


def include_routers(app: FastAPI, read_guard: bool = True) -> None:
    """/health and the dashboard's page open to all; every /v1 route behind the read-key guard when
    reads need the key (an unused guard would still cost a dependency per request). Without the
    guard, the routes (their prefixes, tags and dependencies already set by their routers) join
    the app's table."""
    if read_guard:
        app.include_router(health_router)
        app.include_router(ui_router)
        for router in API_ROUTERS:
            app.include_router(router, dependencies=[ReadAccess])
        install_fast_routes(app, posts=False)  # /health only: the guarded routes keep FastAPI's path
        return
    for router in (health_router, *API_ROUTERS, ui_router):
        app.router.routes.extend(router.routes)
    install_fast_routes(app)  # /health, and in front of sample, explain, predict (no guard to skip here)
    if hasattr(app.router, "_routes_version"):  # FastAPI's cache of the route table (OpenAPI)
        app.router._routes_version += 1
