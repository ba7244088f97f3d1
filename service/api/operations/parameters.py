"""Parameters given by a client, checked against a spec."""

from __future__ import annotations

from typing import Any

from execplain.rules.errors import InputError
from execplain.rules.experiences import check_bounds, parse_parameters

__all__ = ["check_parameters"]


def check_parameters(spec: Any, parameters: Any, field: str = "parameters", bounded: bool = False) -> None:
    """Parameters of ``spec`` (names, finite numbers); with ``bounded`` also within the spec's
    bounds (the check a stored experience's parameters pass)."""

    values = parse_parameters(spec, parameters, field, InputError)
    if bounded:
        check_bounds(spec, values, field, InputError)
