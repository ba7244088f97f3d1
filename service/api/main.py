"""All routers of the API."""
from __future__ import annotations

from fastapi import APIRouter

from .deps import ReadAccess
from .routes import actions, experiences, health, jobs, models, reasoning, samples, sim

api_router = APIRouter(dependencies=[ReadAccess])
for module in (actions, experiences, models, reasoning, samples, sim, jobs):
    api_router.include_router(module.router)

health_router = health.router
