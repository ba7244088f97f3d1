"""Background jobs."""
from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path

from ...schemas import JobPublic
from ...schemas.common import ERRORS
from ...store import crud
from .. import operations as ops
from ..deps import ServicesDep, SessionDep

router = APIRouter(prefix="/v1/jobs", tags=["jobs"])


@router.get("/{job_id}", response_model=JobPublic, responses=ERRORS)
def get_job(job_id: Annotated[str, Path(max_length=64)], session: SessionDep, services: ServicesDep) -> Any:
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
