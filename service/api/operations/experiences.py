"""Experiences: validation against their actions' specs, and storage."""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from execplain.rules.errors import ExperienceError
from execplain.rules.experiences import parse_experiences

from ...limits import check_free_json
from ...schemas.common import MAX_ID
from ...store import crud
from ...store.idempotency import IdempotentRequest, idempotent_write, save
from ...store.transfer import record_outcomes
from ..deps import Services
from ..errors import NotFound

__all__ = ["validate_experiences", "check_model_ids", "store_experiences", "remember"]

_INDEX = re.compile(r"^experiences\[(\d+)\]")


def validate_experiences(services: Services, records: Sequence[Mapping[str, Any]]) -> None:
    """Check every record against its action's spec, and its free-form diagnostics against the
    JSON limits; the error names experiences[i]...."""

    settings = services.settings
    for i, rec in enumerate(records):
        if rec.get("diagnostics") is not None:
            check_free_json(rec["diagnostics"], f"experiences[{i}].diagnostics", settings.max_json_depth, settings.max_json_bytes)
    groups: dict[str, list[int]] = {}
    for i, rec in enumerate(records):
        groups.setdefault(rec["action"], []).append(i)
    for action, idx in groups.items():
        spec = services.specs.get(action, field=f"experiences[{idx[0]}].action")
        try:
            parse_experiences(spec, [records[i] for i in idx])
        except ExperienceError as exc:
            field = exc.field
            m = _INDEX.match(field or "")
            if m:
                field = f"experiences[{idx[int(m.group(1))]}]" + field[m.end() :]  # type: ignore[index]
            raise ExperienceError(exc.message, field=field) from None
    check_model_ids(services, records)


def check_model_ids(services: Services, records: Sequence[Mapping[str, Any]]) -> None:
    """Each stored model a record names as ``model_id`` (the one that proposed its parameters)
    exists (else 404) and is of the record's action and, when the model has one, object (else
    422); the error names experiences[i].model_id. A string model_id names a model kept
    elsewhere (a file, another system) and is not checked. One query for the whole batch."""
    named = [(i, rec["model_id"]) for i, rec in enumerate(records) if type(rec.get("model_id")) is int]
    if not named:
        return
    with services.db.session() as session:
        owners = crud.model_owners(session, [mid for _, mid in named if 1 <= mid <= MAX_ID])  # others are no row id
    for i, mid in named:
        where = f"experiences[{i}].model_id"
        if mid not in owners:
            raise NotFound(f"model {mid} not found", field=where)
        action, obj = owners[mid]
        rec = records[i]
        if action != rec["action"]:
            raise ExperienceError(
                f"model {mid} is a model of action {action!r}; this experience is of action {rec['action']!r}", field=where
            )
        if obj is not None and rec.get("object") != obj:
            has = f"of object {rec['object']!r}" if rec.get("object") is not None else "of no object"
            raise ExperienceError(f"model {mid} is a model of object {obj!r}; this experience is {has}", field=where)


def store_experiences(
    services: Services,
    records: Sequence[Mapping[str, Any]],
    idem: IdempotentRequest | None = None,
    answer: Callable[[list[int]], tuple[int, Any]] | None = None,
) -> list[int]:
    """Validate and insert the records in one transaction; with ``idem``, the answer
    (``answer(ids)`` as (status, body); default 201 {"ids": ids}) is stored in it too."""
    validate_experiences(services, records)

    with idempotent_write(services.db, idem) as session:
        ids = crud.add_experiences(session, records)
        record_outcomes(session, records)  # outcomes of transferred models update their Beta counts
        if idem is not None:
            status, body = answer(ids) if answer is not None else (201, {"ids": ids})
            save(session.connection(), idem, status, body)
    services.counts.invalidate()
    return ids


def remember(services: Services, idem: IdempotentRequest, status: int, body: Any) -> None:
    """Store the answer to a request that wrote nothing else (e.g. an unrecorded episode)."""
    with idempotent_write(services.db, idem) as session:
        save(session.connection(), idem, status, body)
