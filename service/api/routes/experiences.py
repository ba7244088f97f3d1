"""Experiences: posted in batches (atomically), listed with filters."""
from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query

from ...schemas import ExperienceIds, ExperiencesCreate, ExperiencesPublic
from ...schemas.common import ERRORS, Name
from ...store import crud
from .. import operations as ops
from ..deps import ServicesDep, SessionDep, WriteAccess
from ..idempotency import IDEMPOTENT, IdempotencyDep

router = APIRouter(prefix="/v1/experiences", tags=["experiences"])


@router.post("", response_model=ExperienceIds, status_code=201, dependencies=[WriteAccess], openapi_extra=IDEMPOTENT, responses=ERRORS)
def post_experiences(body: ExperiencesCreate, services: ServicesDep, idem: IdempotencyDep) -> Any:
    """Store experience records (all or none); each is checked against its action's spec. With an
    Idempotency-Key, a retry answers the first result and stores nothing again."""
    records = [r.model_dump(exclude_unset=True) for r in body.experiences]
    return {"ids": ops.store_experiences(services, records, idem)}


@router.get("", response_model=ExperiencesPublic, responses=ERRORS)
def list_experiences(session: SessionDep, action: Annotated[Name | None, Query()] = None,
                     object: Annotated[Name | None, Query()] = None,
                     limit: Annotated[int, Query(ge=1, le=1000)] = 100, offset: Annotated[int, Query(ge=0, le=2**62)] = 0) -> Any:
    """Stored experiences in id order, optionally of one action and object, with the total count."""
    rows, total = crud.list_experiences(session, action, object, limit, offset)
    return {"experiences": [{**r.record, "id": r.id} for r in rows], "total": total}
