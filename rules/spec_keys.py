"""The keys of an action spec as data: one table the validator checks against and the reference
page (docs/spec.md) documents; adding an optional key is one line here.

``SPEC_KEYS[section][key]`` gives the key's type, whether it is required, its default as the
reference page shows it, and a one-line meaning. Sections are the top-level document
(``action``) and the entries of its lists and objects.
"""

from __future__ import annotations

import difflib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .errors import SpecError

__all__ = ["Key", "SPEC_KEYS", "TYPES", "RELATION_OPERATORS", "check_entry", "suggest", "entry_type_error", "is_finite_number"]


@dataclass(frozen=True)
class Key:
    """One key of a spec section: its type (a name in ``TYPES``), required or its default, meaning."""

    type: str
    required: bool = False
    default: str = ""
    doc: str = ""


RELATION_OPERATORS: dict[str, str] = {
    "<": "true iff quantity < threshold",
    "<=": "true iff quantity <= threshold",
    ">": "true iff quantity > threshold",
    ">=": "true iff quantity >= threshold",
    "abs<=": "true iff |quantity| <= threshold (threshold >= 0)",
    "abs<": "true iff |quantity| < threshold (threshold > 0)",
}

SPEC_KEYS: dict[str, dict[str, Key]] = {
    "action": {
        "schema": Key("string", default='"execplain.action/1"', doc="the spec format and its version"),
        "name": Key("name", True, doc="the action's name (file name without .json)"),
        "kind": Key("kind", True, doc='"free" (parameters only) or "constrained" (constraint features from the context)'),
        "description": Key("string", default='""', doc="what the action does, for people"),
        "context": Key("list", True, doc="the context fields the robot observes (entries below)"),
        "parameters": Key("list", True, doc="the action parameters x (entries below), at least one"),
        "definitions": Key(
            "object",
            default="{}",
            doc="name -> expression, usable by every other expression; any order (resolved by name, cycles are errors)",
        ),
        "features": Key(
            "list", True, doc="the GP input g(E): expressions over parameters, context and definitions; every parameter drives at least one"
        ),
        "relations": Key("list", True, doc="the relation vocabulary r(E), at least one (entries below)"),
        "axioms": Key("list", default="[]", doc="domain axioms over literals (entries below)"),
        "mode": Key("object_or_null", default="null", doc="the qualitative mode relation Q on the context, or null for one mode"),
    },
    "context": {
        "name": Key("name", True, doc="field name, used in expressions"),
        "size": Key(
            "integer",
            default="1",
            doc="how many numbers, at most 1024 (1: a number, use it bare; k: a vector, index it name[0] .. name[k-1])",
        ),
        "unit": Key("string", default='""', doc="unit, e.g. m"),
        "description": Key("string", default='""', doc="meaning, for people"),
    },
    "parameters": {
        "name": Key("name", True, doc="parameter name, used in expressions and as a JSON key"),
        "low": Key("number", True, doc="lower bound (hard; the sampler and fixes stay inside)"),
        "high": Key("number", True, doc="upper bound, above low"),
        "unit": Key("string", default='""', doc="unit (m, s, rad set the margin fixes keep: 1 cm, 0.05 s, 0.02 rad)"),
        "description": Key("string", default='""', doc="meaning, for people"),
        "relative_to": Key(
            "object_or_null",
            default="null (metres)",
            doc='{"min": field, "max": field, "axis": i}: the value is in half extents of that context box along the axis (metres = value x (max[axis] - min[axis]) / 2), so samples and relations move across object sizes (rules/relative.py)',
        ),
    },
    "features": {
        "name": Key("name", True, doc="feature name"),
        "parameter": Key("name", doc="the parameter this feature is, at most once per parameter (give parameter or expr, not both)"),
        "expr": Key(
            "expression",
            doc="any expression over parameters, context and definitions, e.g. duration - rx / 0.1 (a mixed feature); from the context only it is a constraint",
        ),
        "unit": Key("string", default='the parameter\'s unit, else ""', doc="unit of the feature"),
    },
    "relations": {
        "name": Key("name", True, doc="relation name (an ASP constant)"),
        "expr": Key("expression", True, doc="the quantity behind the relation, one number per experience"),
        "op": Key("operator", doc="boolean relation: compare the quantity with threshold (give op and threshold, or cuts and values)"),
        "threshold": Key("number", doc="the boolean relation's threshold (with op)"),
        "cuts": Key("numbers", doc="ordinal relation: increasing cut points; value i holds for cuts[i-1] <= quantity < cuts[i]"),
        "values": Key("names", doc="ordinal relation: one value name more than cuts (not true/false)"),
        "quantity": Key("string", default="the expr text", doc="how explanations name the quantity, e.g. p_x - min(B_x)"),
        "unit": Key("string", default='""', doc="the quantity's unit"),
        "parameters": Key(
            "names",
            default="the parameters expr depends on",
            doc="the parameters that drive the relation (counterfactuals, diagnosis, correction move only these)",
        ),
        "text": Key("object", default="{}", doc="value -> sentence (keys true/false, or the ordinal values)"),
    },
    "axioms": {
        "at_most_one": Key("literals", doc="at most one of these literals holds (give exactly one key per axiom)"),
        "at_least_one": Key("literals", doc="at least one of these literals holds"),
    },
    "mode": {
        "name": Key("name", True, doc="the mode relation's name"),
        "expr": Key("expression", True, doc="its quantity, from the context only"),
        "cuts": Key("numbers", True, doc="increasing cut points"),
        "values": Key("names", True, doc="the mode names, one more than cuts"),
        "quantity": Key("string", default="the expr text", doc="how explanations name the quantity"),
        "unit": Key("string", default='""', doc="the quantity's unit"),
    },
}

TYPES: dict[str, str] = {
    "string": "a JSON string",
    "name": "a string: a lower-case letter, then letters, digits, _ (not the ASP keyword not)",
    "kind": '"free" or "constrained"',
    "integer": "a positive integer",
    "number": "a finite number",
    "numbers": "a non-empty list of finite numbers",
    "names": "a list of names",
    "expression": "an expression string (see Expressions)",
    "operator": "one of the relation operators (see Operators)",
    "list": "a JSON list of entries",
    "object": "a JSON object",
    "object_or_null": "a JSON object or null",
    "literals": "a list of [relation, value] pairs",
}


def suggest(word: str, valid: Any) -> str:
    """'; did you mean X?' for the nearest valid word, else the list of valid ones."""
    options = sorted(str(v) for v in valid)
    near = difflib.get_close_matches(str(word), options, n=1, cutoff=0.6)
    if near:
        return f"; did you mean {near[0]!r}?"
    return f"; expected one of: {', '.join(options)}" if options else ""


def is_finite_number(value: Any) -> bool:
    """An int or float (not a bool) that is a finite float: no NaN, no infinity, no integer beyond
    a float's range."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:  # an integer beyond float range
        return False


def _type_ok(value: Any, type_name: str) -> bool:
    match type_name:
        case "string" | "name" | "expression" | "operator" | "kind":
            return isinstance(value, str)
        case "integer":
            return isinstance(value, int) and not isinstance(value, bool)
        case "number":
            return is_finite_number(value)
        case "numbers" | "names" | "literals" | "list":
            return isinstance(value, list)
        case "object":
            return isinstance(value, Mapping)
        case "object_or_null":
            return value is None or isinstance(value, Mapping)
    raise AssertionError(type_name)


def entry_type_error(where: str, expected: str, value: Any) -> SpecError:
    return SpecError(f"expected {expected}, got {type(value).__name__ if value is not None else 'null'}", field=where or None)


def _key_path(where: str, key: Any) -> str:
    """The JSON path of ``key`` under ``where``: ``where.key``, or ``where["..."]`` for a key that is
    no plain identifier (an empty key, one with dots or spaces)."""
    text = str(key)
    if text.isidentifier() and len(text) <= 64:
        return f"{where}.{text}" if where else text
    return f"{where}[{json.dumps(text[:64])}]"


def check_entry(raw: Any, section: str, where: str) -> Mapping[str, Any]:
    """``raw`` as an object of ``section``: no unknown key (nearest suggested), required keys
    present, every value of its key's JSON type; errors name ``where`` (the entry's path).

    Returns the entry without optional keys set to null (null means "the default")."""
    if not isinstance(raw, Mapping):
        raise entry_type_error(where, "an object", raw)
    keys = SPEC_KEYS[section]
    for k in raw:
        if k not in keys:
            shown = repr(k[:40]) + ("..." if len(k) > 40 else "") if isinstance(k, str) else repr(k)
            raise SpecError(f"unknown key {shown}{suggest(str(k)[:64], keys)}", field=_key_path(where, k))
    out = {k: v for k, v in raw.items() if v is not None or keys[k].required}
    for k, key in keys.items():
        if key.required and k not in out:
            raise SpecError(f"missing key {k!r}", field=f"{where}.{k}" if where else k)
        if k in out and not _type_ok(out[k], key.type):
            raise entry_type_error(f"{where}.{k}" if where else k, TYPES[key.type], out[k])
    return out
