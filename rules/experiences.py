"""Experience records (the JSONL format of the CLI and the REST API), validated into arrays.

A record is ``{"action", "object", "context", "parameters", "success", "severity"}`` plus optional
provenance (``source``, ``robot_id``, ``seed``, ``model_id``, ``time``). Validation names the
field (``experiences[3].context.handle_min``) and never silently drops data.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ExperienceError, InputError
from .names import check_name, check_text
from .spec import ActionSpec

__all__ = [
    "ExperienceSet",
    "SEVERITIES",
    "CONTEXT_LIMIT",
    "box_fields",
    "is_number",
    "finite_float",
    "json_text",
    "parse_context",
    "parse_parameters",
    "parse_experiences",
    "check_bounds",
    "read_experiences",
    "read_jsonl_lines",
]

SEVERITIES = ("none", "failure", "severe")
# a context value's largest magnitude: a million of its unit (metres, seconds) is far beyond any
# scene, and F's squared distances over such values stay far from overflow (1e12 << 1.8e308)
CONTEXT_LIMIT = 1e6
_OPTIONAL = {"object", "source", "robot_id", "seed", "model_id", "time", "severity", "id", "diagnostics"}
_NAMED = ("object", "source", "robot_id")  # provenance fields that hold names (rules.names)


@dataclass(frozen=True)
class ExperienceSet:
    """n validated experiences of one action as arrays: context fields, parameters (n, p), labels."""

    spec: ActionSpec
    context: dict[str, np.ndarray]
    parameters: np.ndarray
    success: np.ndarray
    severity: tuple[str, ...]
    objects: tuple[str | None, ...]

    def __len__(self) -> int:
        return int(self.success.shape[0])


def json_text(value: Any) -> str:
    """A value as JSON spells it (true, null, "x"), for error messages about JSON input."""
    try:
        return json.dumps(value)[:60]
    except (TypeError, ValueError):
        return repr(value)[:60]


_NUMBERS = (int, float, np.integer, np.floating)  # numpy's scalars too: Python callers hand in arrays


def is_number(v: Any) -> bool:
    """A number as input: Python's or numpy's int or float, not a boolean."""
    return isinstance(v, _NUMBERS) and not isinstance(v, (bool, np.bool_))


def finite_float(v: Any, where: str, error: type[Exception] = InputError) -> float:
    """A number (see :func:`is_number`) as a finite float; ``error`` naming ``where`` for NaN,
    infinity, or an integer too large for a float (Python's ints have no bound; floats end near
    1.8e308)."""
    try:
        x = float(v)
    except OverflowError:
        digits = int(int(v).bit_length() * 0.30103) + 1  # str() of a long int is itself refused past 4,300 digits
        raise error(
            f"must be a finite number: an integer of about {digits} digits does not fit in a float (at most about 1.8e308)", field=where
        ) from None  # type: ignore[call-arg]
    if not math.isfinite(x):
        raise error(f"must be finite, got {v!r}", field=where)  # type: ignore[call-arg]
    return x


def _finite_vector(value: Any, size: int, where: str, error: type[Exception]) -> list[float]:
    if isinstance(value, np.ndarray):  # a numpy vector (or a 0-d array for a size-1 field), as a list
        if value.ndim > 1:
            raise error(f"expected a list of {size} numbers, got an array of shape {value.shape}", field=where)  # type: ignore[call-arg]
        value = value.tolist() if value.ndim else value.item()
    if size == 1 and is_number(value):
        value = [value]
    if not isinstance(value, (list, tuple)):
        raise error(f"expected a list of {size} numbers, got {type(value).__name__}", field=where)  # type: ignore[call-arg]
    if len(value) != size:
        raise error(f"expected {size} numbers, got {len(value)}", field=where)  # type: ignore[call-arg]
    out = []
    for i, v in enumerate(value):
        if not is_number(v):
            raise error(f"expected a number, got {json_text(v)}", field=f"{where}[{i}]")  # type: ignore[call-arg]
        out.append(finite_float(v, f"{where}[{i}]", error))
    return out


def parse_context(spec: ActionSpec, context: Any, where: str = "context", error: type[Exception] = InputError) -> dict[str, np.ndarray]:
    """One context object -> arrays with a leading row dimension of 1 (broadcastable)."""
    if not isinstance(context, Mapping):
        raise error("expected an object", field=where)  # type: ignore[call-arg]
    names = {f.name for f in spec.context}
    unknown = sorted(set(context) - names)
    if unknown:
        raise error(f"unknown context field(s) {unknown} for action {spec.name!r}; expected {sorted(names)}", field=where)  # type: ignore[call-arg]
    out = {}
    for f in spec.context:
        if f.name not in context:
            raise error(f"missing context field (action {spec.name!r} needs {sorted(names)})", field=f"{where}.{f.name}")  # type: ignore[call-arg]
        at = f"{where}.{f.name}"
        vec = _finite_vector(context[f.name], f.size, at, error)
        for i, x in enumerate(vec):
            if abs(x) > CONTEXT_LIMIT:
                index = f"[{i}]" if f.size > 1 or isinstance(context[f.name], (list, tuple)) else ""
                raise error(
                    f"{x!r} is beyond the limit of a context value, |x| <= {CONTEXT_LIMIT:g} ({f.unit or 'its unit'})",  # type: ignore[call-arg]
                    field=at + index,
                )
        out[f.name] = np.asarray([vec[0]] if f.size == 1 else [vec])
    _check_boxes(spec, out, where, error)
    return out


def box_fields(spec: ActionSpec) -> list[tuple[str, str]]:
    """The (X_min, X_max) context field pairs of equal size: by convention the corners of a box."""
    sizes = {f.name: f.size for f in spec.context}
    return [(n, n[:-4] + "_max") for n in sizes if n.endswith("_min") and sizes.get(n[:-4] + "_max") == sizes[n]]


def _check_boxes(spec: ActionSpec, ctx: Mapping[str, np.ndarray], where: str, error: type[Exception]) -> None:
    """A box's minimum corner is nowhere above its maximum (a swapped box describes no object)."""
    for lo_name, hi_name in box_fields(spec):
        lo, hi = np.atleast_1d(ctx[lo_name][0]), np.atleast_1d(ctx[hi_name][0])
        bad = np.flatnonzero(lo > hi)
        if bad.size:
            i = int(bad[0])
            index = f"[{i}]" if np.ndim(ctx[lo_name][0]) else ""
            raise error(f"{float(hi[i])!r} is below {lo_name}{index} = {float(lo[i])!r}", field=f"{where}.{hi_name}{index}")  # type: ignore[call-arg]


def parse_parameters(spec: ActionSpec, parameters: Any, where: str = "parameters", error: type[Exception] = InputError) -> np.ndarray:
    """One parameter object -> a (p,) vector in the spec's parameter order."""
    if not isinstance(parameters, Mapping):
        raise error("expected an object", field=where)  # type: ignore[call-arg]
    names = spec.parameter_names
    unknown = sorted(set(parameters) - set(names))
    missing = [n for n in names if n not in parameters]
    if unknown or missing:
        raise error(f"expected parameters {list(names)}; unknown {unknown}, missing {missing}", field=where)  # type: ignore[call-arg]
    values = []
    for n in names:
        v = parameters[n]
        if not is_number(v):
            raise error(f"expected a number, got {json_text(v)}", field=f"{where}.{n}")  # type: ignore[call-arg]
        values.append(finite_float(v, f"{where}.{n}", error))
    return np.asarray(values)


def check_bounds(spec: ActionSpec, vector: np.ndarray, where: str = "parameters", error: type[Exception] = ExperienceError) -> None:
    """Each parameter of a parsed vector (:func:`parse_parameters`) lies in its spec bounds
    [low, high]; ``error`` names the first that does not, with its bounds."""
    for q, x in zip(spec.parameters, vector.tolist()):
        if not q.low <= x <= q.high:
            unit = f" {q.unit}" if q.unit else ""
            raise error(
                f"{x!r} is outside the bounds of action {spec.name!r}: {q.name} lies in [{q.low!r}, {q.high!r}]{unit}",  # type: ignore[call-arg]
                field=f"{where}.{q.name}",
            )


def parse_experiences(
    spec: ActionSpec, records: Sequence[Mapping[str, Any]], *, object_name: str | None = None, where: str = "experiences"
) -> ExperienceSet:
    """Validate records of ``spec``'s action (optionally only those of ``object_name``) into arrays:
    names by :mod:`execplain.rules.names`, parameters finite and within the spec's bounds, context values
    finite with magnitude at most :data:`CONTEXT_LIMIT`."""
    if object_name is not None:
        check_name(object_name, "object")
    ctx_rows: dict[str, list[np.ndarray]] = {f.name: [] for f in spec.context}
    params, success, severity, objects = [], [], [], []
    for i, rec in enumerate(records):
        w = f"{where}[{i}]"
        if not isinstance(rec, Mapping):
            raise ExperienceError("expected an object", field=w)
        for key in ("action", "context", "parameters", "success"):
            if key not in rec:
                raise ExperienceError("missing field", field=f"{w}.{key}")
        unknown = sorted(set(rec) - _OPTIONAL - {"action", "context", "parameters", "success"})
        if unknown:
            raise ExperienceError(f"unknown field(s) {unknown}", field=w)
        if rec["action"] != spec.name:
            check_name(rec["action"], f"{w}.action", error=ExperienceError)
            raise ExperienceError(f"action {rec['action']!r} does not match {spec.name!r}", field=f"{w}.action")
        if isinstance(rec.get("object"), str) and not rec["object"].strip():  # an empty name would be learned from as an object
            raise ExperienceError("must name an object (omit the field for an experience of no particular object)", field=f"{w}.object")
        for key in _NAMED:  # every name of a record by one rule: it may reach a program, a file or a log line
            if rec.get(key) is not None:
                check_name(rec[key], f"{w}.{key}", error=ExperienceError)
        if isinstance(rec.get("model_id"), str):
            check_text(rec["model_id"], f"{w}.model_id", error=ExperienceError)
        obj = rec.get("object")
        if object_name is not None and obj != object_name:
            continue
        if not isinstance(rec["success"], bool):
            raise ExperienceError(f"expected true or false, got {json_text(rec['success'])}", field=f"{w}.success")
        sev = rec.get("severity", "none" if rec["success"] else "failure")
        if sev not in SEVERITIES:
            raise ExperienceError(f"expected one of {list(SEVERITIES)}, got {json_text(sev)}", field=f"{w}.severity")
        if rec["success"] and sev != "none":
            raise ExperienceError("a successful experience has severity 'none'", field=f"{w}.severity")
        ctx = parse_context(spec, rec["context"], f"{w}.context", ExperienceError)
        for name, arr in ctx.items():
            ctx_rows[name].append(arr)
        vector = parse_parameters(spec, rec["parameters"], f"{w}.parameters", ExperienceError)
        check_bounds(spec, vector, f"{w}.parameters")  # an experience outside the bounds would stretch F's inputs at every later learn
        params.append(vector)
        success.append(rec["success"])
        severity.append(sev)
        objects.append(obj)
    context = {
        name: (np.concatenate(rows) if rows else np.zeros((0,) if f.size == 1 else (0, f.size)))
        for f, (name, rows) in zip(spec.context, ctx_rows.items())
    }
    matrix = np.asarray(params, dtype=float).reshape(len(params), len(spec.parameters))
    return ExperienceSet(spec, context, matrix, np.asarray(success, dtype=bool), tuple(severity), tuple(objects))


def read_experiences(path: str | Path) -> list[dict[str, Any]]:
    """The experience records of a JSONL file (one JSON object a line, blank lines skipped), as
    :func:`execplain.reasoning.learn_model` takes them; a malformed line raises ExperienceError naming it.
    Records are validated against a spec when learning (:func:`parse_experiences`)."""
    return [rec for _, rec in read_jsonl_lines(path)]


def read_jsonl_lines(path: str | Path) -> list[tuple[int, dict[str, Any]]]:
    """(line number, record) for every non-blank line, so later errors can name the line."""
    records: list[tuple[int, dict[str, Any]]] = []
    with open(path, "rb") as fh:
        for lineno, raw in enumerate(fh, start=1):
            try:
                line = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise ExperienceError(f"{path}:{lineno}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
            if not line.strip():
                continue
            try:
                rec = json.loads(line, parse_constant=_reject_constant)
            except (json.JSONDecodeError, ValueError, RecursionError) as exc:
                raise ExperienceError(f"{path}:{lineno}: malformed JSON: {exc}") from None
            if not isinstance(rec, dict):
                raise ExperienceError(f"{path}:{lineno}: expected a JSON object")
            records.append((lineno, rec))
    return records


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not a finite number")
