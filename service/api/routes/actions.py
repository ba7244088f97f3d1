"""Action specs: the shipped ones and those registered through the API."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, Path, Query, Response

from execplain.rules.errors import SpecError, UnknownActionError

from ...schemas import ActionPublic, ActionsPublic
from ...schemas.common import ERRORS, ErrorResponse, Name
from .. import operations as ops
from ..deps import ServicesDep, SettingsDep, WriteAccess
from ..idempotency import IDEMPOTENT, IdempotencyDep, public
from ..listing import CURSOR_QUERY, encode_row, page_response, paginate
from ..responses import OrjsonResponse

router = APIRouter(prefix="/v1/actions", tags=["actions"])

ActionName = Annotated[Name, Path(description="action name")]


@router.get("", response_model=ActionsPublic)
def list_actions(
    services: ServicesDep,
    settings: SettingsDep,
    limit: Annotated[int, Query(ge=1, le=1000)] = 1000,
    cursor: Annotated[str | None, Query(max_length=128, description=CURSOR_QUERY)] = None,
) -> Any:
    """All actions by name: shipped, registered and the user's own; a user's spec file that does
    not validate is listed under ``invalid`` with its error instead of failing the whole list. A
    page stops early at EXECPLAIN_MAX_LISTING_BYTES; while actions remain, ``next_cursor``
    continues after the last one."""

    invalid: list[dict[str, Any]] = []

    def entries() -> Any:
        for name in services.specs.names():
            if cursor is not None and name <= cursor:
                continue
            try:
                spec = services.specs.get(name)
            except SpecError as exc:
                invalid.append({"name": name, "field": exc.field, "message": exc.message})
                continue
            yield name, ops.action_public(spec, services.specs.origin(name) or "registered")

    page = paginate(
        entries(),
        lambda e: encode_row(ActionPublic.model_validate(e[1]).model_dump(mode="json")),
        lambda e: e[0],
        limit,
        settings.max_listing_bytes,
    )
    return page_response("actions", page, invalid=invalid)


@router.get("/{name}", response_model=ActionPublic, responses=ERRORS)
def get_action(name: ActionName, services: ServicesDep) -> Any:
    """One action's spec: parameters, context fields, modes and the full declaration."""

    try:
        spec = services.specs.get(name, field="name")
    except UnknownActionError as exc:
        raise ops.NotFound(exc.message, field="name") from None
    return ops.action_public(spec, services.specs.origin(name) or "registered")


@router.post(
    "",
    response_model=ActionPublic,
    status_code=201,
    dependencies=[WriteAccess],
    openapi_extra=IDEMPOTENT,
    responses={**ERRORS, 409: {"model": ErrorResponse, "description": "name taken"}},
)
def register_action(
    services: ServicesDep,
    idem: IdempotencyDep,
    spec: Annotated[dict[str, Any], Body(description="an action spec (schema execplain.action/1), as in rules/specs/*.json")],
) -> Any:
    """Register a declared action spec; its name must not be shipped or registered (a user's file
    in $EXECPLAIN_ACTIONS_PATH is replaced by it)."""
    body, _ = ops.register_action(services, spec, idem=idem, answer=lambda body: public(ActionPublic, body))
    return OrjsonResponse(body, status_code=201)


@router.put(
    "/{name}",
    response_model=ActionPublic,
    dependencies=[WriteAccess],
    responses={
        **ERRORS,
        201: {"model": ActionPublic, "description": "registered (the name was new)"},
        409: {"model": ErrorResponse, "description": "a shipped action"},
    },
)
def replace_action(
    name: ActionName,
    services: ServicesDep,
    response: Response,
    spec: Annotated[dict[str, Any], Body(description="the new definition (schema execplain.action/1) named as in the path")],
) -> Any:
    """Define or replace a user action's spec; models learned before keep the spec they were learned with."""
    public_, created = ops.register_action(services, spec, replace=True, name=name)
    if created:
        response.status_code = 201
    return public_
