"""The OpenAPI document: FastAPI's, plus the API key's security schemes on the operations that
need the key (the guards read the headers themselves, so FastAPI cannot see them)."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from fastapi.routing import APIRoute, iter_route_contexts

from ..settings import Settings
from .deps import INLINE_WRITE_GUARD, require_read_key, require_write_key, security_schemes

__all__ = ["custom_openapi"]


def _dependencies(route: Any) -> set[Any]:
    """Every dependency callable of a route, however deep."""
    calls, stack = set(), list(getattr(route, "dependant", None) and route.dependant.dependencies or [])
    while stack:
        d = stack.pop()
        calls.add(d.call)
        stack.extend(d.dependencies)
    return calls


def custom_openapi(app: FastAPI, settings: Settings) -> dict[str, Any]:
    """The OpenAPI document, with the key's security schemes on the operations that need it (the
    guards read the headers themselves)."""
    if app.openapi_schema is not None:
        return app.openapi_schema
    doc = get_openapi(title=app.title, version=app.version, description=app.description, routes=app.routes)
    keyed = settings.api_key is not None and bool(settings.api_key.get_secret_value())
    if not keyed:
        app.openapi_schema = doc
        return doc
    doc.setdefault("components", {})["securitySchemes"] = security_schemes()

    for route in iter_route_contexts(app.routes):  # included routers' routes with their effective dependencies
        if not isinstance(route.original_route, APIRoute):
            continue
        calls = _dependencies(route)
        if route.original_route.endpoint in INLINE_WRITE_GUARD:
            calls.add(require_write_key)
        if not (require_write_key in calls or (require_read_key in calls and settings.read_key_required)):
            continue
        for method in getattr(route, "methods", None) or ():
            op = doc.get("paths", {}).get(getattr(route, "path_format", ""), {}).get(method.lower())
            if op is not None:
                op["security"] = [{"APIKeyHeader": []}, {"HTTPBearer": []}]
    app.openapi_schema = doc
    return doc
