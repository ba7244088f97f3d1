"""Experiences: posted in batches (atomically), listed with filters."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from ...schemas import ExperienceIds, ExperiencesCreate, ExperiencesPublic
from ...schemas.common import ERRORS
from ...store import crud
from ...store.tables import ExperienceRow
from .. import operations as ops
from ..deps import ServicesDep, SessionDep, SettingsDep, WriteAccess
from ..idempotency import IDEMPOTENT, IdempotencyDep
from ..listing import ActionFilter, IdCursor, Limit, ObjectFilter, Offset, encode_row, page_response, paginate

router = APIRouter(prefix="/v1/experiences", tags=["experiences"])


@router.post("", response_model=ExperienceIds, status_code=201, dependencies=[WriteAccess], openapi_extra=IDEMPOTENT, responses=ERRORS)
def post_experiences(body: ExperiencesCreate, services: ServicesDep, idem: IdempotencyDep) -> Any:
    """Store experience records (all or none); each is checked against its action's spec. With an
    Idempotency-Key, a retry answers the first result and stores nothing again."""
    records = [r.model_dump(exclude_unset=True) for r in body.experiences]
    return {"ids": ops.store_experiences(services, records, idem)}


@router.get("", response_model=ExperiencesPublic, responses=ERRORS)
def list_experiences(
    session: SessionDep,
    settings: SettingsDep,
    action: ActionFilter = None,
    object: ObjectFilter = None,
    limit: Limit = 100,
    offset: Offset = 0,
    cursor: IdCursor = None,
) -> Any:
    """Stored experiences in id order, optionally of one action and object, with the total count.
    A page holds at most ``limit`` rows and stops early at EXECPLAIN_MAX_LISTING_BYTES; while rows
    remain, ``next_cursor`` continues after the last one."""
    total = crud.count_matching(session, ExperienceRow, action, object)
    rows = crud.page_rows(session, ExperienceRow, action, object, int(cursor) if cursor is not None else None, offset, limit + 1)
    page = paginate(rows, _encode, lambda r: r.id, limit, settings.max_listing_bytes)
    return page_response("experiences", page, total=total)


def _encode(row: ExperienceRow) -> bytes:
    return encode_row(
        {**row.record, "id": row.id},
        lambda rec: {**{k: v for k, v in rec.items() if k != "diagnostics"}, "diagnostics": {"unreadable": "nested too deeply to list"}},
    )
