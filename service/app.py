"""The FastAPI application: ``create_app(settings)`` wires the store, caches, job runner,
middleware, error handlers and routers. Started by ``execplain serve``."""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware
from threadpoolctl import threadpool_limits

from .api.connection import HeadAsGet, HeaderGuard, KeepConnectionOn500
from .api.deps import Services
from .api.docs import install_docs
from .api.errors import install_error_handlers
from .api.idempotency import install_idempotency
from .api.main import include_routers
from .api.middleware import AccessLog, BodyGuard
from .api.openapi import custom_openapi
from .jobs import JobManager
from .learner import BackgroundLearner, LearnPolicy
from .settings import Settings, get_settings
from .store.cache import ModelCache, SpecResolver
from .store.counts import RowCounts
from .store.db import Database
from .store.learn_queue import LearnQueue
from .store.seed import load_seed_data
from .store.writer import SampleWriter

__all__ = ["create_app", "build_services", "openapi_document", "prepare_database"]

log = logging.getLogger("execplain.app")

DESCRIPTION = """Explainable execution models of robot actions (Mitrevski et al., IROS 2020):
relational preconditions learned as ASP rules and verified by clingo, plus a Gaussian-process
success model. Post experiences, learn model versions, sample parameters and ask why.

Errors are JSON: `{"detail": {"field": "<JSON path or null>", "message": "...", "code": "..."}}`;
422 invalid input, 404 unknown id, 409 learning or sampling impossible, 413 body too large, 415 a body that is not uncompressed application/json,
401 missing API key (writes, when `EXECPLAIN_API_KEY` is set), 408 a body that did not arrive in time, 429 a limit on jobs or
registered actions reached (with `Retry-After` where it frees up with time).

Writes take an optional `Idempotency-Key` header: a retry with the same key and body answers the
first result (`Idempotent-Replayed: true`) and stores nothing twice."""


def build_services(settings: Settings) -> Services:
    db = Database(settings.database_url)
    return Services(
        settings=settings,
        db=db,
        models=ModelCache(db, settings.model_cache_size),
        specs=SpecResolver(db),
        jobs=JobManager(db, settings.sim_workers, settings.max_open_jobs),
        writer=SampleWriter(db),
        counts=RowCounts(db, settings.health_ttl_s),
        learns=LearnQueue(db, settings.max_waiting_learns),
    )


def _prepare(db: Database, jobs: JobManager, settings: Settings) -> None:
    db.create_all()
    interrupted = jobs.fail_interrupted()
    if interrupted:
        log.info("marked %d interrupted job(s) as failed", interrupted)
    if settings.seed_on_start:
        load_seed_data(db, settings.seed_dir)


def prepare_database(settings: Settings) -> None:
    """Once per server, before its workers start: create the tables, mark jobs a previous server
    left running as failed, load the seed data into an empty database."""
    db = Database(settings.database_url)
    try:
        _prepare(db, JobManager(db, 1), settings)
    finally:
        db.dispose()


def _routes(settings: Settings, lifespan: Any = None) -> FastAPI:
    """The application's routes, error handlers, docs and OpenAPI document: no store, thread or job."""
    app = FastAPI(title="execplain", version="0.1.0", description=DESCRIPTION, lifespan=lifespan, docs_url=None, redoc_url=None)
    install_error_handlers(app)
    install_idempotency(app)
    include_routers(app, read_guard=settings.read_key_required)
    install_docs(app)
    app.openapi = lambda: custom_openapi(app, settings)  # type: ignore[method-assign]
    return app


def openapi_document(settings: Settings | None = None) -> dict[str, Any]:
    """The OpenAPI document ``create_app(settings)`` serves, built without opening the database or
    starting a thread (for schema-driven tests and generated clients)."""
    return _routes(settings or get_settings()).openapi()


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or get_settings()
    # one BLAS thread per server process: requests do small triangular solves and matrix products,
    # which multithreaded BLAS makes slower (thread hand-offs, workers contending for the cores)
    import scipy.linalg  # noqa: F401  (load scipy's BLAS too, so that the limit reaches it)

    threadpool_limits(limits=1)
    services = build_services(settings)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        if settings.prepare_on_start:
            _prepare(services.db, services.jobs, settings)
        learner = BackgroundLearner(
            services.db,
            LearnPolicy(settings.learn_every_n, settings.learn_every_s, settings.refit_growth),
            settings.learn_poll_s,
            queue=services.learns,
        )
        learner.start()
        app.state.learner = learner
        try:
            yield
        finally:
            learner.stop()
            services.writer.stop()
            services.jobs.shutdown()
            services.db.dispose()

    app = _routes(settings, lifespan)
    app.state.services = services
    if settings.cors_origins:
        app.add_middleware(CORSMiddleware, allow_origins=settings.cors_origins, allow_methods=["*"], allow_headers=["*"])
    app.add_middleware(BodyGuard, max_bytes=settings.max_body_bytes, timeout_s=settings.body_timeout_s)
    app.add_middleware(HeadAsGet)
    app.add_middleware(HeaderGuard, max_count=settings.max_header_count, max_bytes=settings.max_header_bytes)
    app.add_middleware(KeepConnectionOn500)
    app.add_middleware(AccessLog)  # outermost: every answer is logged, a 500 and a refused header too
    return app
