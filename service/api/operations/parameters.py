"""Parameters given by a client, checked against a spec."""
from __future__ import annotations

from typing import Any

from rules.errors import InputError

__all__ = ["check_parameters"]


def check_parameters(spec: Any, parameters: Any, field: str = "parameters", bounded: bool = False) -> None:
    """Parameters of ``spec`` (names, finite numbers); with ``bounded`` also within the spec's bounds."""
    from rules.experiences import parse_parameters

    values = parse_parameters(spec, parameters, field, InputError)
    if bounded:
        for p, v in zip(spec.parameters, values.tolist()):
            if not p.low <= v <= p.high:
                raise InputError(f"must be within [{p.low:g}, {p.high:g}] {p.unit}".rstrip(), field=f"{field}.{p.name}")
