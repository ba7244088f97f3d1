"""Background jobs."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path

from ...schemas import JobPublic
from ...schemas.common import ERRORS, ErrorResponse
from ...store import crud
from .. import operations as ops
from ..deps import ServicesDep, SessionDep, WriteAccess

router = APIRouter(prefix="/v1/jobs", tags=["jobs"])


JobId = Annotated[str, Path(max_length=64, description="the job id POST /v1/sim/experiments answered")]


@router.get("/{job_id}", response_model=JobPublic, responses=ERRORS)
def get_job(job_id: JobId, session: SessionDep, services: ServicesDep) -> Any:
    """A job's status, progress (0 to 1, episodes done over episodes planned) and, when done, its result or error."""
    row = crud.get_job(session, job_id)
    if row is None:
        raise ops.NotFound(f"job {job_id!r} not found", field="job_id")
    out = {c: getattr(row, c) for c in JobPublic.model_fields}
    if row.status == "running":
        live = services.jobs.progress(job_id)
        if live is not None:
            out["progress"] = max(float(out.get("progress") or 0.0), live)
    return out


@router.delete(
    "/{job_id}",
    response_model=JobPublic,
    dependencies=[WriteAccess],
    responses={**ERRORS, 409: {"model": ErrorResponse, "description": "the job has finished already"}},
)
def cancel_job(job_id: JobId, services: ServicesDep) -> Any:
    """Cancel a queued or running job: a queued one never starts, a running one's process is
    stopped; the job ends ``cancelled`` and stores nothing. Answers the job as it now stands."""
    try:
        cancelled = services.jobs.cancel(job_id)
    except KeyError:
        raise ops.NotFound(f"job {job_id!r} not found", field="job_id") from None
    with services.db.session() as session:
        row = crud.get_job(session, job_id)
    if row is None:  # pragma: no cover - jobs are never deleted
        raise ops.NotFound(f"job {job_id!r} not found", field="job_id")
    if not cancelled:
        raise ops.Conflict(f"job {job_id!r} has finished ({row.status}); there is nothing to cancel", field="job_id")
    return {c: getattr(row, c) for c in JobPublic.model_fields}
