"""Dependencies as named aliases: the services, a read session, the API key guards."""

from __future__ import annotations

import hmac
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated, Any

from fastapi import Depends, HTTPException, Request
from fastapi.security import APIKeyHeader, HTTPBearer
from sqlalchemy.orm import Session

from ..jobs import JobManager
from ..settings import Settings
from ..store.cache import ModelCache, SpecResolver
from ..store.counts import RowCounts
from ..store.db import Database
from ..store.learn_queue import LearnQueue
from ..store.writer import SampleWriter

__all__ = [
    "Services",
    "ServicesDep",
    "SessionDep",
    "SettingsDep",
    "WriteAccess",
    "ReadAccess",
    "get_services",
    "get_session",
    "security_schemes",
    "require_write_key",
    "require_read_key",
    "INLINE_WRITE_GUARD",
    "guards_writes_inline",
]

api_key_header = APIKeyHeader(name="X-API-Key", auto_error=False, description="the server's EXECPLAIN_API_KEY")
bearer = HTTPBearer(auto_error=False, description="the server's EXECPLAIN_API_KEY as a bearer token")


@dataclass
class Services:
    """What the routes use, built once per app: settings, database, caches and the job runner."""

    settings: Settings
    db: Database
    models: ModelCache
    specs: SpecResolver
    jobs: JobManager
    writer: SampleWriter
    counts: RowCounts
    learns: LearnQueue


async def get_services(request: Request) -> Services:  # async: no threadpool hop per request
    return request.app.state.services


ServicesDep = Annotated[Services, Depends(get_services)]


async def get_settings_dep(request: Request) -> Settings:
    return request.app.state.services.settings


SettingsDep = Annotated[Settings, Depends(get_settings_dep)]


def get_session(request: Request) -> Iterator[Session]:
    with request.app.state.services.db.session() as session:
        yield session


SessionDep = Annotated[Session, Depends(get_session)]


def _check_key(settings: Settings, request: Request) -> None:
    expected = settings.api_key.get_secret_value() if settings.api_key is not None else ""
    if not expected:
        return
    given = request.headers.get("x-api-key")
    if given is None:
        scheme, _, token = (request.headers.get("authorization") or "").partition(" ")
        given = token.strip() if scheme.lower() == "bearer" and token.strip() else None
    # compare_digest on bytes: constant time whatever the content
    if given is None or not hmac.compare_digest(given.encode("utf-8", "surrogatepass"), expected.encode("utf-8")):
        raise HTTPException(
            401,
            detail={"message": "missing or wrong API key (header X-API-Key)", "field": "X-API-Key"},
            headers={"WWW-Authenticate": "Bearer"},
        )


# One dependency each, reading the headers itself: FastAPI resolves every sub-dependency per
# request, and four of them (two security schemes, the settings, the guard) cost more than a
# bare route. The schemes still appear in the OpenAPI document (see security_schemes).
async def require_write_key(request: Request) -> None:
    """Writes need the API key when EXECPLAIN_API_KEY is set."""
    _check_key(request.app.state.services.settings, request)


async def require_read_key(request: Request) -> None:
    """Reads need the API key only when EXECPLAIN_READ_KEY_REQUIRED is true."""
    settings = request.app.state.services.settings
    if settings.read_key_required:
        _check_key(settings, request)


WriteAccess = Depends(require_write_key)
ReadAccess = Depends(require_read_key)
# endpoints that call require_write_key themselves (the hottest write: a sub-dependency costs
# FastAPI a parameter pass of its own per request); the OpenAPI document marks them as guarded
INLINE_WRITE_GUARD: set[Any] = set()


def guards_writes_inline(endpoint: Any) -> Any:
    """Register an endpoint that awaits ``require_write_key(request)`` first thing."""
    INLINE_WRITE_GUARD.add(endpoint)
    return endpoint


def security_schemes() -> dict[str, Any]:
    """The OpenAPI security schemes the guards accept: X-API-Key, or the key as a bearer token."""
    return {
        "APIKeyHeader": api_key_header.model.model_dump(mode="json", by_alias=True, exclude_none=True),
        "HTTPBearer": bearer.model.model_dump(mode="json", by_alias=True, exclude_none=True),
    }
