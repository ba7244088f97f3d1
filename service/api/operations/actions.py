"""Action specs: the public form, and registering a new one."""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ...store import crud
from ..deps import Services
from ..errors import Conflict

__all__ = ["action_public", "register_action"]


def action_public(spec: Any, origin: str) -> dict[str, Any]:
    return {"name": spec.name, "kind": spec.kind, "description": spec.description, "origin": origin,
            "parameters": list(spec.parameter_names), "context": {c.name: c.size for c in spec.context},
            "modes": list(spec.modes), "spec": spec.to_dict()}


def register_action(services: Services, doc: Mapping[str, Any]) -> dict[str, Any]:
    from rules.spec import spec_from_dict

    spec = spec_from_dict(doc)
    if services.specs.shipped(spec.name) is not None:
        raise Conflict(f"action {spec.name!r} is shipped with execplain and cannot be redefined", field="name")
    from sqlalchemy.exc import IntegrityError

    try:
        with services.db.write() as session:
            if crud.get_action(session, spec.name) is not None:
                raise Conflict(f"action {spec.name!r} is already registered", field="name")
            crud.add_action(session, spec.name, spec.to_dict())
    except IntegrityError:
        raise Conflict(f"action {spec.name!r} is already registered", field="name") from None
    return action_public(spec, "registered")
