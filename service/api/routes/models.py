"""Model versions: learn, list, read, rules and exports."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Path
from fastapi.responses import PlainTextResponse

from ...schemas import ModelCreate, ModelPublic, ModelsPublic
from ...schemas.common import ERRORS, MAX_ID, ErrorResponse, PathId
from ...store import crud
from ...store.tables import ModelRow
from .. import operations as ops
from ..deps import ServicesDep, SessionDep, SettingsDep, WriteAccess
from ..idempotency import IDEMPOTENT, IdempotencyDep, public
from ..listing import ActionFilter, IdCursor, Limit, ObjectFilter, Offset, encode_row, page_response, paginate
from ..responses import OrjsonResponse

router = APIRouter(prefix="/v1/models", tags=["models"])

ModelId = Annotated[PathId, Path(ge=1, le=MAX_ID, description="model id")]


@router.post(
    "",
    response_model=ModelPublic,
    status_code=201,
    dependencies=[WriteAccess],
    openapi_extra=IDEMPOTENT,
    responses={**ERRORS, 409: {"model": ErrorResponse, "description": "learning impossible (no experiences, a mode without successes)"}},
)
def learn_model(body: ModelCreate, services: ServicesDep, idem: IdempotencyDep) -> Any:
    """Learn a new model version from the stored experiences of the action (and object). With an
    Idempotency-Key, a retry answers the first version instead of learning another."""

    def answer(row: Any) -> Any:
        return public(ModelPublic, ops.model_public(row, with_ids=True))

    row = ops.learn(services, body.action, body.object, body.entropy_threshold, idem, answer, noise=body.noise, seed=body.seed)
    return OrjsonResponse(answer(row), status_code=201)


@router.get("", response_model=ModelsPublic, responses=ERRORS)
def list_models(
    session: SessionDep,
    settings: SettingsDep,
    action: ActionFilter = None,
    object: ObjectFilter = None,
    limit: Limit = 100,
    offset: Offset = 0,
    cursor: IdCursor = None,
) -> Any:
    """Model versions in id order, optionally of one action and object. A page holds at most
    ``limit`` rows and stops early at EXECPLAIN_MAX_LISTING_BYTES; while rows remain,
    ``next_cursor`` continues after the last one."""
    total = crud.count_matching(session, ModelRow, action, object)
    rows = crud.page_rows(session, ModelRow, action, object, int(cursor) if cursor is not None else None, offset, limit + 1)
    page = paginate(
        rows,
        lambda r: encode_row(ModelPublic.model_validate(ops.model_public(r)).model_dump(mode="json")),
        lambda r: r.id,
        limit,
        settings.max_listing_bytes,
    )
    return page_response("models", page, total=total)


@router.get("/{model_id}", response_model=ModelPublic, responses=ERRORS)
def get_model(model_id: ModelId, session: SessionDep) -> Any:
    """One model version with its preconditions per mode and the experiences it was learned from."""
    row = crud.get_model(session, model_id)
    if row is None:
        raise ops.NotFound(f"model {model_id} not found", field="model_id")
    return ops.model_public(row, with_ids=True)


@router.get("/{model_id}/document", responses=ERRORS)
def get_model_document(model_id: ModelId, session: SessionDep) -> Any:
    """The full MODEL.json document (usable with the CLI: execplain rules/sample/check)."""
    row = crud.get_model(session, model_id)
    if row is None:
        raise ops.NotFound(f"model {model_id} not found", field="model_id")
    return row.document


@router.get("/{model_id}/rules", response_class=PlainTextResponse, responses=ERRORS)
def get_rules(model_id: ModelId, services: ServicesDep) -> str:
    """The model's ASP program (facts + checker encoding), as `execplain rules` prints it."""
    return ops.export(services, model_id, "asp")


@router.get("/{model_id}/export", response_class=PlainTextResponse, responses=ERRORS)
def export_model(model_id: ModelId, services: ServicesDep, format: Literal["pddl", "asp", "text"] = "pddl") -> str:
    """The learned rules as a PDDL domain, the ASP program, or words."""
    return ops.export(services, model_id, format)
