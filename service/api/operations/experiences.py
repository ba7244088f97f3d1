"""Experiences: validation against their actions' specs, and storage."""
from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

from rules.errors import ExperienceError

from ...store import crud
from ..deps import Services

__all__ = ["validate_experiences", "store_experiences"]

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


def store_experiences(services: Services, records: Sequence[Mapping[str, Any]]) -> list[int]:
    validate_experiences(services, records)
    with services.db.write() as session:
        return crud.add_experiences(session, records)
