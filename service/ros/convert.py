"""Between the ROS messages of ``execplain_interfaces`` and the REST client's values: contexts
and parameters as ``NamedValues`` lists, literals and causes as their messages. The functions
take the message classes as arguments, so they need no rclpy to test."""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from execplain.client._types import Cause, LiteralExplanation, Model, Value, Violation
from execplain.rules.errors import InputError

__all__ = [
    "context_of",
    "parameters_of",
    "named_values",
    "value_text",
    "literal_message",
    "cause_message",
    "preconditions_text",
    "model_id_of",
    "optional",
    "violation_message",
    "ros_field",
    "optional_number",
    "deadline_of",
]


def _named(items: Sequence[Any], field: str) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {}
    for i, item in enumerate(items):
        name = str(item.name)
        if not name:
            raise InputError("must name a context field or parameter", field=f"{field}[{i}].name")
        if name in out:
            raise InputError(f"{name!r} is given twice", field=f"{field}[{i}].name")
        values = [float(v) for v in item.values]
        for j, v in enumerate(values):
            if not math.isfinite(v):
                raise InputError(f"{name}: must be a finite number, got {v}", field=f"{field}[{i}].values[{j}]")
        out[name] = values
    return out


def context_of(items: Sequence[Any], field: str = "context") -> dict[str, list[float]]:
    """A context from NamedValues: each field's numbers as a list (a size-1 field as a one-number list)."""
    return _named(items, field)


def parameters_of(items: Sequence[Any], field: str = "parameters") -> dict[str, Any]:
    """Parameters from NamedValues: one number each (a list otherwise, which the service refuses naming it)."""
    return {k: (v[0] if len(v) == 1 else v) for k, v in _named(items, field).items()}


def named_values(cls: Any, values: Mapping[str, Any]) -> list[Any]:
    """``{name: number or numbers}`` as a list of ``cls`` (NamedValues) in the mapping's order."""
    out = []
    for name, v in values.items():
        numbers = [float(x) for x in v] if isinstance(v, (list, tuple)) else [float(v)]
        out.append(cls(name=name, values=numbers))
    return out


def value_text(value: Value) -> str:
    """A relation's value as the messages spell it: true/false, or the ordinal value's name."""
    return ("true" if value else "false") if isinstance(value, bool) else str(value)


def literal_message(cls: Any, literal: LiteralExplanation) -> Any:
    return cls(
        relation=literal.relation,
        expected=value_text(literal.expected),
        actual=value_text(literal.actual),
        holds=bool(literal.holds),
        margin=float(literal.margin),
        text=literal.text,
    )


def cause_message(cls: Any, cause: Cause) -> Any:
    return cls(
        literals=[f"{c.relation}={value_text(c.value)}" for c in cause.literals],
        confidence=float(cause.confidence),
        parameter=cause.parameter or "",
        text=cause.text,
    )


def preconditions_text(model: Model) -> str:
    """One line per mode: its precondition literals as the paper writes them (``not behind_x``)."""
    lines = []
    for mode, m in model.modes.items():
        if not m.learned:
            lines.append(f"{mode}: not learned")
            continue
        words: Iterable[str] = (
            p.relation if p.value is True else f"not {p.relation}" if p.value is False else f"{p.relation} = {p.value}"
            for p in m.preconditions
        )
        lines.append(f"{mode}: {', '.join(words)}")
    return "\n".join(lines)


def model_id_of(text: str, field: str = "model") -> int:
    """A model id from the request's string field."""
    try:
        value = int(text.strip())
    except ValueError:
        raise InputError(f"must be a model id (a positive integer), got {text!r}", field=field) from None
    if value < 1:
        raise InputError(f"must be a model id (a positive integer), got {text!r}", field=field)
    return value


def optional(value: float | None) -> float:
    """A missing number as NaN (messages have no null)."""
    return math.nan if value is None else float(value)


def violation_message(cls: Any, violation: Violation) -> Any:
    return cls(
        relation=violation.relation,
        expected=value_text(violation.expected),
        actual=value_text(violation.actual),
        atom=violation.atom or "",
    )


def optional_number(value: float, field: str) -> float | None:
    """A request's number where negative spells "the server's default" (None); 0 is a value."""
    if not math.isfinite(value):
        raise InputError(f"must be a finite number (negative: the default), got {value}", field=field)
    return None if value < 0 else float(value)


def deadline_of(value: float, default: float, field: str = "deadline_s") -> float:
    """A request's deadline in seconds (0: ``default``)."""
    if not math.isfinite(value) or value < 0:
        raise InputError(f"must be a positive number of seconds (0: the node's deadline_s), got {value}", field=field)
    return float(value) or default


# REST body paths a request's ROS fields travel under (the rest keep their names)
_RENAMED = {"model_id": "model", "outcome": "severity", "outcome.severity": "severity", "outcome.success": "success"}
_HEAD = re.compile(r"^experiences\[\d+\]\.")


def ros_field(field: str | None, request: Any) -> str:
    """The ROS request's field for the REST body path ``field`` the service named: ``model_id``
    is ``model``, ``context.handle_min[2]`` is ``context[1].values[2]`` (the NamedValues entry of
    that name), ``experiences[0].parameters.dx`` is ``parameters[0]``; "" where none matches."""
    if not field:
        return ""
    if field.startswith(("context[", "parameters[")):
        return field  # already the request's own (the node's checks name NamedValues entries)
    path = _HEAD.sub("", field, count=1)
    if path in _RENAMED:
        return _RENAMED[path]
    for head in ("context", "parameters"):
        if path == head:
            return head
        if path.startswith(head + "."):
            rest = path[len(head) + 1 :]
            entries = list(getattr(request, head, ()) or ())
            for i, entry in enumerate(entries):
                name = str(entry.name)
                if rest == name or rest.startswith(name + "[") or rest.startswith(name + "."):
                    tail = rest[len(name) :]
                    return f"{head}[{i}]" + (f".values{tail}" if tail.startswith("[") else "")
            return head
    name = re.split(r"[.\[]", path, maxsplit=1)[0]
    return name if hasattr(request, name) else ""
