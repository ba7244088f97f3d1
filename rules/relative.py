"""Object-relative parameters: values in units of a context box's half extent, converted to metres.

A spec parameter declared with ``relative_to`` (see :class:`execplain.rules.spec.Parameter`) is a multiple of
the half extent (max[axis] - min[axis]) / 2 of a box in the context, so one model means the same
grasp on a long and on a short handle. Executors act in metres: these functions convert both ways,
vectorised over rows of contexts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .errors import ExperienceError
from .spec import ActionSpec

__all__ = ["is_relative", "parameter_scale", "to_metric", "from_metric", "relative_experiences"]


def is_relative(spec: ActionSpec) -> bool:
    """Whether any parameter of the action is declared relative to a context box."""
    return any(p.relative_to is not None for p in spec.parameters)


def parameter_scale(spec: ActionSpec, contexts: Mapping[str, np.ndarray]) -> np.ndarray:
    """Metres per unit of each parameter, (n, p): the box half extent, or 1 for absolute ones.

    ``contexts`` maps context fields to arrays (n, size) (or (size,) for one context)."""
    cols = []
    n = max((np.atleast_2d(np.asarray(v, dtype=float)).shape[0] for v in contexts.values()), default=1)
    for p in spec.parameters:
        if p.relative_to is None:
            cols.append(np.ones(n))
            continue
        lo_name, hi_name, axis = p.relative_to
        lo = np.atleast_2d(np.asarray(contexts[lo_name], dtype=float))[:, axis]
        hi = np.atleast_2d(np.asarray(contexts[hi_name], dtype=float))[:, axis]
        half = (hi - lo) / 2
        if (half <= 0).any():
            raise ExperienceError(
                f"box {lo_name}/{hi_name} has no extent along axis {axis}; parameter {p.name!r} is relative to it", field="context"
            )
        cols.append(np.broadcast_to(half, (n,)))
    return np.stack(cols, axis=1)


def _rows(spec: ActionSpec, parameters: Mapping[str, Any]) -> np.ndarray:
    return np.array([float(parameters[p.name]) for p in spec.parameters])


def to_metric(spec: ActionSpec, context: Mapping[str, Any], parameters: Mapping[str, Any]) -> dict[str, float]:
    """One parameter set of ``spec`` in metres (what an executor takes) for this context."""
    scale = parameter_scale(spec, {k: np.asarray(v, dtype=float) for k, v in context.items() if k in _box_fields(spec)})[0]
    return dict(zip(spec.parameter_names, (_rows(spec, parameters) * scale).tolist()))


def from_metric(spec: ActionSpec, context: Mapping[str, Any], parameters: Mapping[str, Any]) -> dict[str, float]:
    """One parameter set in metres expressed in ``spec``'s (relative) units for this context."""
    scale = parameter_scale(spec, {k: np.asarray(v, dtype=float) for k, v in context.items() if k in _box_fields(spec)})[0]
    return dict(zip(spec.parameter_names, (_rows(spec, parameters) / scale).tolist()))


def _box_fields(spec: ActionSpec) -> set[str]:
    return {name for p in spec.parameters if p.relative_to for name in p.relative_to[:2]}


def relative_experiences(spec: ActionSpec, experiences: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Experiences recorded in metres (same parameter names) re-expressed in ``spec``'s units,
    one vectorised division; their ``action`` becomes ``spec.name``."""
    if not experiences:
        return []
    fields = _box_fields(spec)
    try:
        contexts = {f: np.array([e["context"][f] for e in experiences], dtype=float) for f in fields}
        metric = np.array([[float(e["parameters"][p]) for p in spec.parameter_names] for e in experiences])
    except (KeyError, TypeError, ValueError) as exc:
        raise ExperienceError(
            f"cannot re-express the experiences in {spec.name!r}'s units: missing or bad {exc}", field="experiences"
        ) from None
    rel = metric / parameter_scale(spec, contexts)
    out = []
    for e, row in zip(experiences, rel.tolist()):
        d = dict(e)
        d["action"] = spec.name
        d["parameters"] = {name: round(v, 6) for name, v in zip(spec.parameter_names, row)}
        out.append(d)
    return out
