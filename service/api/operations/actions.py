"""Action specs: the public form, and registering a new one."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from sqlalchemy.exc import IntegrityError

from execplain.rules.errors import InputError
from execplain.rules.spec import action_origin, spec_from_dict

from ...limits import LimitReached
from ...store import crud
from ...store.idempotency import IdempotentRequest, idempotent_write, save
from ..deps import Services
from ..errors import Conflict

__all__ = ["action_public", "register_action"]


def action_public(spec: Any, origin: str) -> dict[str, Any]:
    return {
        "name": spec.name,
        "kind": spec.kind,
        "description": spec.description,
        "origin": origin,
        "parameters": list(spec.parameter_names),
        "context": {c.name: c.size for c in spec.context},
        "modes": list(spec.modes),
        "spec": spec.to_dict(),
    }


def register_action(
    services: Services,
    doc: Mapping[str, Any],
    *,
    replace: bool = False,
    name: str | None = None,
    idem: IdempotentRequest | None = None,
    answer: Callable[[dict[str, Any]], Any] = lambda body: body,
) -> tuple[Any, bool]:
    """Store a declared spec (``replace``: a new definition of a registered or user action);
    returns ``answer(action as shown)`` (kept with ``idem``'s key) and whether it was created.
    Models keep the spec they embed."""

    spec = spec_from_dict(doc)
    if name is not None and spec.name != name:
        raise InputError(f"the spec is named {spec.name!r} but the path names {name!r}", field="name")
    if action_origin(spec.name) == "shipped":
        raise Conflict(f"action {spec.name!r} is shipped with execplain and cannot be redefined", field="name")

    body = answer(action_public(spec, "registered"))
    try:
        with idempotent_write(services.db, idem) as session:
            existing = crud.get_action(session, spec.name)
            if existing is not None and not replace:
                raise Conflict(
                    f"action {spec.name!r} is already registered; PUT /v1/actions/{spec.name} replaces its definition", field="name"
                )
            if existing is None and crud.count_actions(session) >= services.settings.max_actions:
                raise LimitReached(
                    f"{services.settings.max_actions} actions are registered, the most this server keeps "
                    "(EXECPLAIN_MAX_ACTIONS); PUT /v1/actions/{name} can still redefine one of them",
                    field="name",
                )
            if existing is not None:
                crud.replace_action(session, spec.name, spec.to_dict())
            else:
                crud.add_action(session, spec.name, spec.to_dict())
            if idem is not None:
                save(session.connection(), idem, 201, body)
    except IntegrityError:
        raise Conflict(f"action {spec.name!r} is already registered", field="name") from None
    return body, existing is None
