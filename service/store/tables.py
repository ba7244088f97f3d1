"""The tables: actions (user-registered specs), experiences, models (immutable versions),
samples (every returned or rejected candidate), jobs, and the answers to writes sent with an
Idempotency-Key."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import JSON, Boolean, DateTime, Float, ForeignKey, Index, Integer, String, UniqueConstraint
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column
from sqlalchemy.types import TypeDecorator

__all__ = ["Base", "ActionRow", "ExperienceRow", "ModelRow", "SampleRow", "JobRow", "JobOwnerRow", "IdempotencyRow", "utcnow"]


def utcnow() -> datetime:
    return datetime.now(UTC)


class UTCDateTime(TypeDecorator[datetime]):
    """Timestamps in UTC, read back timezone-aware also from SQLite (which stores no offset)."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect: Any) -> datetime | None:
        if value is not None and value.tzinfo is None:
            value = value.replace(tzinfo=UTC)
        return value.astimezone(UTC) if value is not None else None

    def process_result_value(self, value: datetime | None, dialect: Any) -> datetime | None:
        if value is not None and value.tzinfo is None:
            value = value.replace(tzinfo=UTC)
        return value


class Base(DeclarativeBase):
    type_annotation_map = {dict[str, Any]: JSON, list[Any]: JSON}


class ActionRow(Base):
    """An action spec declared through the API (shipped specs are not stored)."""

    __tablename__ = "actions"
    name: Mapped[str] = mapped_column(String(128), primary_key=True)
    spec: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)


class ExperienceRow(Base):
    """One experience record as posted (``record``), with the columns we filter on."""

    __tablename__ = "experiences"
    __table_args__ = (Index("ix_experiences_action_object", "action", "object"),)
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    action: Mapped[str] = mapped_column(String(128))
    object: Mapped[str | None] = mapped_column(String(256), nullable=True)
    success: Mapped[bool] = mapped_column(Boolean)
    severity: Mapped[str] = mapped_column(String(16))
    source: Mapped[str | None] = mapped_column(String(64), nullable=True)
    record: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)


class ModelRow(Base):
    """An immutable model version of (action, object); ``object_key`` is '' for all objects so the
    uniqueness of versions holds (SQL treats NULLs as distinct)."""

    __tablename__ = "models"
    __table_args__ = (UniqueConstraint("action", "object_key", "version", name="uq_models_version"),)
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    action: Mapped[str] = mapped_column(String(128))
    object: Mapped[str | None] = mapped_column(String(256), nullable=True)
    object_key: Mapped[str] = mapped_column(String(256), default="")
    version: Mapped[int] = mapped_column(Integer)
    n_experiences: Mapped[int] = mapped_column(Integer)
    entropy_threshold: Mapped[float] = mapped_column(Float)
    document: Mapped[dict[str, Any]] = mapped_column(JSON)
    experience_ids: Mapped[list[Any]] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)


class SampleRow(Base):
    """A candidate of Algorithm 2 that was returned (accepted) or rejected, with why."""

    __tablename__ = "samples"
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    model_id: Mapped[int] = mapped_column(ForeignKey("models.id"), index=True)
    candidate: Mapped[int] = mapped_column(Integer)  # index in draw order within its request
    context: Mapped[dict[str, Any]] = mapped_column(JSON)
    parameters: Mapped[dict[str, Any]] = mapped_column(JSON)
    accepted: Mapped[bool] = mapped_column(Boolean)
    verified: Mapped[bool] = mapped_column(Boolean)
    mode: Mapped[str] = mapped_column(String(128))
    success_mean: Mapped[float | None] = mapped_column(Float, nullable=True)
    success_std: Mapped[float | None] = mapped_column(Float, nullable=True)
    reasons: Mapped[list[Any]] = mapped_column(JSON)
    violated: Mapped[list[Any]] = mapped_column(JSON)
    explanation: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)
    seed: Mapped[int | None] = mapped_column(Integer, nullable=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    tau: Mapped[float | None] = mapped_column(
        Float, nullable=True
    )  # the request's tau, so /why judges F as the sampler did (null: rows stored before it was kept; 0.5)


class JobRow(Base):
    """A background job (a simulated experiment): status, progress in [0, 1], result or error."""

    __tablename__ = "jobs"
    id: Mapped[str] = mapped_column(String(64), primary_key=True)
    kind: Mapped[str] = mapped_column(String(64))
    status: Mapped[str] = mapped_column(String(16))  # queued | running | succeeded | failed | cancelled
    progress: Mapped[float] = mapped_column(Float, default=0.0)
    request: Mapped[dict[str, Any]] = mapped_column(JSON)
    result: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)
    error: Mapped[str | None] = mapped_column(String(2000), nullable=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)


class JobOwnerRow(Base):
    """The process running a job (host, pid and the process's start time, so a reused pid is not
    taken for it): at start-up a server fails only the jobs whose process is gone, not those of
    another server on the same database. A table of its own, so older databases gain it."""

    __tablename__ = "job_owners"
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id"), primary_key=True)
    host: Mapped[str] = mapped_column(String(255))
    pid: Mapped[int] = mapped_column(Integer)
    started: Mapped[str] = mapped_column(String(64))


class IdempotencyRow(Base):
    """The first answer to a write sent with an ``Idempotency-Key``, committed in the same
    transaction as the write itself; (endpoint, key) is unique, so a retry or a concurrent
    duplicate finds it instead of writing again. ``fingerprint`` (SHA-256 of the query and body)
    tells a retry from a different request reusing the key."""

    __tablename__ = "idempotency_keys"
    __table_args__ = (UniqueConstraint("endpoint", "key", name="uq_idempotency_endpoint_key"),)
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    endpoint: Mapped[str] = mapped_column(String(512))
    key: Mapped[str] = mapped_column(String(255))
    fingerprint: Mapped[str] = mapped_column(String(64))
    status_code: Mapped[int] = mapped_column(Integer)
    response: Mapped[Any] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
