"""Vectorised relation grounding r(E) -> S in N^{n x k} (paper Sec. III-C, eq. 8-10) and g(E) -> X.

All functions take an *environment*: a dict of arrays holding the context fields (shape (n, size)
or (n,) for size-1 fields), the parameters (n,) and the spec's definitions, for all n rows at once.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .spec import ActionSpec, Relation

__all__ = ["environment", "quantities", "ground", "ground_mode", "mode_quantity", "features", "feature_jacobian", "relation_codes"]

Env = dict[str, np.ndarray]


def environment(spec: ActionSpec, context: Mapping[str, np.ndarray], parameters: np.ndarray) -> Env:
    """Build the evaluation environment; ``parameters`` is (n, p) in the spec's parameter order.

    Context arrays may have a leading dimension of 1 to broadcast one context over n candidates.
    """
    env: Env = {f.name: np.asarray(context[f.name], dtype=float) for f in spec.context}
    params = np.asarray(parameters, dtype=float)
    # the row count, under a key no spec name can take (names start with a lower-case letter)
    env[_N] = np.asarray(max([params.shape[0]] + [np.shape(v)[0] for v in env.values() if np.ndim(v) >= 1]))
    for j, name in enumerate(spec.parameter_names):
        env[name] = params[:, j]
    for name, expr in spec.definitions:
        env[name] = expr(env)
    return env


_N = "_rows"


def _rows(env: Env) -> int:
    return int(env[_N])


def _column(value: np.ndarray, n: int) -> np.ndarray:
    value = np.asarray(value)
    return value if value.shape == (n,) else np.broadcast_to(value, (n,))


def quantities(spec: ActionSpec, env: Env) -> np.ndarray:
    """The numeric quantity behind each relation, (n, k), in the relation's unit."""
    n = _rows(env)
    return np.stack([_column(r.expr(env), n) for r in spec.relations], axis=1)


def relation_codes(relation: Relation, q: np.ndarray) -> np.ndarray:
    """Integer codes of one relation from its quantity values (vectorised)."""
    if relation.op is None:
        return np.searchsorted(np.asarray(relation.cuts), q, side="right")
    t = relation.threshold
    match relation.op:
        case "<":
            return q < t
        case "<=":
            return q <= t
        case ">":
            return q > t
        case ">=":
            return q >= t
        case "abs<=":
            return np.abs(q) <= t
        case "abs<":
            return np.abs(q) < t
    raise AssertionError(relation.op)


def ground(spec: ActionSpec, env: Env, q: np.ndarray | None = None) -> np.ndarray:
    """S = r(E): (n, k) codes (``spec.code_dtype``), 1/0 for boolean relations, the value index for ordinal ones."""
    q = quantities(spec, env) if q is None else q
    out = np.empty(q.shape, dtype=spec.code_dtype)
    for j, rel in enumerate(spec.relations):
        out[:, j] = relation_codes(rel, q[:, j])
    return out


def ground_mode(spec: ActionSpec, env: Env) -> np.ndarray:
    """Mode index per row (eq. 10's distance relation); zeros for single-mode actions."""
    n = _rows(env)
    if spec.mode is None:
        return np.zeros(n, dtype=spec.code_dtype)
    q = _column(spec.mode.expr(env), n)
    return np.searchsorted(np.asarray(spec.mode.cuts), q, side="right").astype(spec.code_dtype)


def mode_quantity(spec: ActionSpec, env: Env) -> np.ndarray | None:
    """The numeric quantity behind the mode relation (e.g. the object-goal distance)."""
    if spec.mode is None:
        return None
    return _column(spec.mode.expr(env), _rows(env))


def features(spec: ActionSpec, env: Env) -> np.ndarray:
    """X = g(E): (n, w) GP inputs; constraint dimensions from the context, the rest the parameters."""
    n = _rows(env)
    cols = [_column(env[f.parameter] if f.parameter else f.expr(env), n) for f in spec.features]  # type: ignore[misc]
    return np.stack(cols, axis=1).astype(float)


def feature_jacobian(spec: ActionSpec, env: Env) -> np.ndarray:
    """dX/dP = d g(E) / d parameters: (n, w, p), exact (forward-mode differentiation of each
    expression's syntax tree through the definitions); the chain rule for F's gradient per parameter."""
    n, p = _rows(env), len(spec.parameters)
    eye = np.eye(p)
    tangents: dict[str, np.ndarray | None] = {name: np.broadcast_to(eye[j], (n, p)) for j, name in enumerate(spec.parameter_names)}
    for name, expr in spec.definitions:
        tangents[name] = expr.tangent(env, tangents) if expr.names else None
    out = np.zeros((n, len(spec.features), p))
    for k, f in enumerate(spec.features):
        if f.parameter is not None:
            out[:, k, spec.parameter_names.index(f.parameter)] = 1.0
        elif f.parameters:
            t = f.expr.tangent(env, tangents)  # type: ignore[union-attr]
            if t is not None:
                out[:, k, :] = np.broadcast_to(t, (n, p))
    return out
