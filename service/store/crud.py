"""Queries and writes on the tables; plain functions taking a Session (no HTTP here)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from sqlalchemy import func, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from .db import Database
from .tables import ActionRow, ExperienceRow, JobRow, ModelRow, SampleRow, utcnow

__all__ = [
    "add_experiences",
    "list_experiences",
    "experience_records",
    "add_action",
    "replace_action",
    "get_action",
    "list_action_rows",
    "add_model",
    "get_model",
    "list_models",
    "add_samples",
    "get_sample",
    "add_job",
    "get_job",
    "update_job",
    "count_rows",
    "experiences_by_ids",
    "model_owners",
    "page_rows",
    "count_matching",
    "action_names",
    "count_actions",
    "count_open_jobs",
    "start_job",
    "finish_job",
    "cancel_job",
    "OPEN_JOB_STATES",
]

_VERSION_RETRIES = 5


def add_experiences(session: Session, records: Sequence[Mapping[str, Any]]) -> list[int]:
    """Insert validated records (in one transaction, so all or none) and return their ids."""
    rows = []
    for rec in records:
        doc = {k: v for k, v in rec.items() if k != "id"}
        rows.append(
            ExperienceRow(
                action=doc["action"],
                object=doc.get("object"),
                success=bool(doc["success"]),
                severity=str(doc.get("severity") or ("none" if doc["success"] else "failure")),
                source=doc.get("source") if isinstance(doc.get("source"), str) else None,
                record=doc,
            )
        )
    session.add_all(rows)
    session.flush()
    return [r.id for r in rows]


def _experience_filter(stmt: Any, action: str | None, object_name: str | None) -> Any:
    if action is not None:
        stmt = stmt.where(ExperienceRow.action == action)
    if object_name is not None:
        stmt = stmt.where(ExperienceRow.object == object_name)
    return stmt


def list_experiences(
    session: Session, action: str | None, object_name: str | None, limit: int, offset: int
) -> tuple[list[ExperienceRow], int]:
    total = session.scalar(_experience_filter(select(func.count(ExperienceRow.id)), action, object_name)) or 0
    stmt = _experience_filter(select(ExperienceRow), action, object_name).order_by(ExperienceRow.id).limit(limit).offset(offset)
    return list(session.scalars(stmt)), int(total)


def _model_filter(stmt: Any, action: str | None, object_name: str | None) -> Any:
    if action is not None:
        stmt = stmt.where(ModelRow.action == action)
    if object_name is not None:
        stmt = stmt.where(ModelRow.object == object_name)
    return stmt


_FILTERS: dict[type, Callable[[Any, str | None, str | None], Any]] = {ExperienceRow: _experience_filter, ModelRow: _model_filter}


def count_matching(session: Session, table: type[ExperienceRow] | type[ModelRow], action: str | None, object_name: str | None) -> int:
    """How many experiences or models are of ``action`` and ``object_name`` (None: any)."""
    return int(session.scalar(_FILTERS[table](select(func.count(table.id)), action, object_name)) or 0)


def page_rows(
    session: Session,
    table: type[ExperienceRow] | type[ModelRow],
    action: str | None,
    object_name: str | None,
    after: int | None,
    offset: int,
    limit: int,
) -> Any:
    """The rows of a listing page in id order, after id ``after`` and then ``offset`` rows, at most
    ``limit`` of them, read from the database in small batches as the caller iterates (a page
    that stops early at its byte budget never loads the rest)."""
    stmt = _FILTERS[table](select(table), action, object_name)
    if after is not None:
        stmt = stmt.where(table.id > after)
    # rows one at a time from SQLite (a fetch is a function call there, and a page that stops at a
    # 7 MB row then decodes no other); batches from a server, where a fetch is a round trip
    batch = 1 if session.get_bind().dialect.name == "sqlite" else 32
    stmt = stmt.order_by(table.id).limit(limit).offset(offset).execution_options(yield_per=batch)
    return session.scalars(stmt)


def experience_records(session: Session, action: str, object_name: str | None) -> tuple[list[int], list[dict[str, Any]]]:
    """Ids and records of every stored experience of ``action`` (and ``object_name``), in id order."""
    stmt = _experience_filter(select(ExperienceRow.id, ExperienceRow.record), action, object_name).order_by(ExperienceRow.id)
    ids, records = [], []
    for eid, rec in session.execute(stmt):
        ids.append(int(eid))
        records.append(rec)
    return ids, records


def add_action(session: Session, name: str, spec: Mapping[str, Any]) -> ActionRow:
    row = ActionRow(name=name, spec=dict(spec))
    session.add(row)
    session.flush()
    return row


def replace_action(session: Session, name: str, spec: Mapping[str, Any]) -> ActionRow:
    """Store a new definition of a registered action (models keep the spec they embed)."""
    row = session.get(ActionRow, name)
    if row is None:
        return add_action(session, name, spec)
    row.spec = dict(spec)
    session.flush()
    return row


def get_action(session: Session, name: str) -> ActionRow | None:
    return session.get(ActionRow, name)


def list_action_rows(session: Session) -> list[ActionRow]:
    return list(session.scalars(select(ActionRow).order_by(ActionRow.name)))


def action_names(session: Session) -> list[str]:
    """The names of the registered actions, sorted (without loading their specs)."""
    return list(session.scalars(select(ActionRow.name).order_by(ActionRow.name)))


def count_actions(session: Session) -> int:
    return int(session.scalar(select(func.count()).select_from(ActionRow)) or 0)


def add_model(
    db: Database,
    action: str,
    object_name: str | None,
    document: Mapping[str, Any],
    experience_ids: Sequence[int],
    within: Callable[[Session, ModelRow], None] | None = None,
) -> ModelRow:
    """Store a new immutable version: max(version) + 1 of (action, object), retried if another
    writer took the number first (the unique constraint decides); ``within(session, row)`` runs
    in the same transaction after the row is flushed (e.g. to store the answer to the request)."""
    key = object_name or ""
    for attempt in range(_VERSION_RETRIES):
        try:
            with db.write() as session:
                current = session.scalar(select(func.max(ModelRow.version)).where(ModelRow.action == action, ModelRow.object_key == key))
                row = ModelRow(
                    action=action,
                    object=object_name,
                    object_key=key,
                    version=int(current or 0) + 1,
                    n_experiences=int(document.get("n_experiences", len(experience_ids))),
                    entropy_threshold=float(document.get("entropy_threshold", 0.1)),
                    document=dict(document),
                    experience_ids=list(experience_ids),
                )
                session.add(row)
                session.flush()
                if within is not None:
                    within(session, row)
            return row
        except IntegrityError:
            if attempt == _VERSION_RETRIES - 1:
                raise
    raise AssertionError("unreachable")


def get_model(session: Session, model_id: int) -> ModelRow | None:
    return session.get(ModelRow, model_id)


def model_owners(session: Session, ids: Sequence[int], chunk: int = 900) -> dict[int, tuple[str, str | None]]:
    """(action, object) of each stored model among ``ids`` (an id not stored is absent), without
    loading the documents; queried in chunks as SQLite caps bound variables."""
    unique = sorted(set(int(i) for i in ids))
    out: dict[int, tuple[str, str | None]] = {}
    for start in range(0, len(unique), chunk):
        stmt = select(ModelRow.id, ModelRow.action, ModelRow.object).where(ModelRow.id.in_(unique[start : start + chunk]))
        out.update((int(mid), (action, obj)) for mid, action, obj in session.execute(stmt))
    return out


def list_models(session: Session, action: str | None, object_name: str | None, limit: int, offset: int) -> tuple[list[ModelRow], int]:
    def where(stmt: Any) -> Any:
        if action is not None:
            stmt = stmt.where(ModelRow.action == action)
        if object_name is not None:
            stmt = stmt.where(ModelRow.object == object_name)
        return stmt

    total = session.scalar(where(select(func.count(ModelRow.id)))) or 0
    rows = session.scalars(where(select(ModelRow)).order_by(ModelRow.id).limit(limit).offset(offset))
    return list(rows), int(total)


def add_samples(session: Session, rows: Sequence[SampleRow]) -> list[int]:
    session.add_all(rows)
    session.flush()
    return [r.id for r in rows]


def get_sample(session: Session, sample_id: int) -> SampleRow | None:
    return session.get(SampleRow, sample_id)


def add_job(session: Session, job_id: str, kind: str, request: Mapping[str, Any]) -> JobRow:
    row = JobRow(id=job_id, kind=kind, status="queued", progress=0.0, request=dict(request))
    session.add(row)
    session.flush()
    return row


def get_job(session: Session, job_id: str) -> JobRow | None:
    return session.get(JobRow, job_id)


def update_job(session: Session, job_id: str, **values: Any) -> None:
    row = session.get(JobRow, job_id)
    if row is not None:
        for k, v in values.items():
            setattr(row, k, v)
        row.updated_at = utcnow()


OPEN_JOB_STATES = ("queued", "running")


def count_open_jobs(session: Session) -> int:
    """Jobs queued or running on this database (by any server)."""
    return int(session.scalar(select(func.count(JobRow.id)).where(JobRow.status.in_(OPEN_JOB_STATES))) or 0)


def _set_job_if(session: Session, job_id: str, states: Sequence[str], **values: Any) -> bool:
    res = session.execute(update(JobRow).where(JobRow.id == job_id, JobRow.status.in_(states)).values(**values, updated_at=utcnow()))
    return bool(res.rowcount)  # type: ignore[attr-defined]


def start_job(session: Session, job_id: str) -> bool:
    """queued -> running; False when the job is no longer queued (cancelled meanwhile)."""
    return _set_job_if(session, job_id, ("queued",), status="running", progress=0.0)


def finish_job(session: Session, job_id: str, **values: Any) -> bool:
    """Record a running job's end (status, result or error); False when it was cancelled first."""
    return _set_job_if(session, job_id, ("running",), **values)


def cancel_job(session: Session, job_id: str) -> bool | None:
    """Mark a queued or running job cancelled: True; False when it had finished; None when there is no such job."""
    if session.get(JobRow, job_id) is None:
        return None
    return _set_job_if(session, job_id, OPEN_JOB_STATES, status="cancelled", error="cancelled by a client (DELETE /v1/jobs/{id})")


def count_rows(session: Session, table: type) -> int:
    return int(session.scalar(select(func.count()).select_from(table)) or 0)


def experiences_by_ids(session: Session, ids: Sequence[int], chunk: int = 900) -> list[dict[str, Any]]:
    """The records of the given experience ids, in id order (queried in chunks: SQLite caps bound variables)."""
    out: list[tuple[int, dict[str, Any]]] = []
    unique = sorted(set(int(i) for i in ids))
    for start in range(0, len(unique), chunk):
        stmt = select(ExperienceRow.id, ExperienceRow.record).where(ExperienceRow.id.in_(unique[start : start + chunk]))
        out.extend((int(eid), rec) for eid, rec in session.execute(stmt))
    return [rec for _, rec in sorted(out, key=lambda t: t[0])]
