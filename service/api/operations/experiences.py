"""Experiences: validation against their actions' specs, and storage."""
from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from rules.errors import ExperienceError

from ...store import crud
from ...store.idempotency import IdempotentRequest, idempotent_write, save
from ..deps import Services

__all__ = ["validate_experiences", "store_experiences", "remember"]

_INDEX = re.compile(r"^experiences\[(\d+)\]")


def validate_experiences(services: Services, records: Sequence[Mapping[str, Any]]) -> None:
    """Check every record against its action's spec; the error names experiences[i]...."""
    from rules.experiences import parse_experiences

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
                field = f"experiences[{idx[int(m.group(1))]}]" + field[m.end():]  # type: ignore[index]
            raise ExperienceError(exc.message, field=field) from None


def store_experiences(services: Services, records: Sequence[Mapping[str, Any]], idem: IdempotentRequest | None = None,
                      answer: Callable[[list[int]], tuple[int, Any]] | None = None) -> list[int]:
    """Validate and insert the records in one transaction; with ``idem``, the answer
    (``answer(ids)`` as (status, body); default 201 {"ids": ids}) is stored in it too."""
    validate_experiences(services, records)
    from ...store.transfer import record_outcomes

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
