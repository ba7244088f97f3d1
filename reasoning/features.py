"""F through its features: the chain rule from F's input x = g(context, parameters) to the parameters.

A spec's features may be expressions over parameters and context (a pull's duration offset
``duration - rx / 0.1``), so F's input is no longer the parameters themselves. What the verbs ask
per parameter goes through the exact Jacobian dX/dP (:func:`execplain.rules.relations.feature_jacobian`):
F's gradient per parameter, F's length scale per parameter, and the parameters whose features
equal a training point's in another context (where guided centres its proposal). Pure functions
over numpy arrays, vectorised over rows.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from execplain.rules.relations import environment, feature_jacobian, features

if TYPE_CHECKING:
    from execplain.rules.spec import ActionSpec

    from .sparse import AnySuccessModel as SuccessModel

__all__ = [
    "features_at",
    "jacobian_at",
    "parameter_gradient",
    "parameter_length_scales",
    "parameter_drivers",
    "invert_features",
    "feature_table",
]

INVERT_STEPS = 12  # Gauss-Newton steps (an affine feature needs one)


def features_at(spec: "ActionSpec", context: Mapping[str, np.ndarray], P: np.ndarray) -> np.ndarray:
    """X = g(context, P): (n, w) for parameter rows P (n, p) in one parsed context."""
    return features(spec, environment(spec, context, np.asarray(P, dtype=float)))


def jacobian_at(spec: "ActionSpec", context: Mapping[str, np.ndarray], P: np.ndarray) -> np.ndarray:
    """dX/dP (n, w, p) at parameter rows P (n, p) in one parsed context."""
    return feature_jacobian(spec, environment(spec, context, np.asarray(P, dtype=float)))


def parameter_gradient(sm: "SuccessModel", X: np.ndarray, J: np.ndarray) -> np.ndarray:
    """dF/dP = dF/dX dX/dP (n, p): which way F's mean rises per parameter (the chain rule)."""
    return np.einsum("nw,nwp->np", sm.mean_gradient(X), J)


def parameter_length_scales(length_scale: np.ndarray, J: np.ndarray) -> np.ndarray:
    """F's length scale per parameter (n, p): the move of parameter j alone that changes F's
    kernel distance by one, 1 / sqrt(sum_k (dX_k/dP_j / l_k)^2) (l_j for a parameter that is
    its own feature; +inf for one that moves no feature here)."""
    with np.errstate(divide="ignore"):
        return 1.0 / np.sqrt(np.sum((J / length_scale[None, :, None]) ** 2, axis=1))


def parameter_drivers(sm: "SuccessModel", X: np.ndarray, J: np.ndarray, names: tuple[str, ...]) -> list[tuple[tuple[str, float], ...]]:
    """Per row, the parameters by how much F's mean changes per (parameter) length scale, largest
    first, with the signed gradient (positive: increasing the parameter raises F)."""
    grad = parameter_gradient(sm, X, J)
    ls = parameter_length_scales(sm.length_scale, J)
    grad = np.where(np.isfinite(ls), grad * np.where(np.isfinite(ls), ls, 0.0), 0.0)
    order = np.argsort(-np.abs(grad), axis=1, kind="stable")
    return [tuple((names[j], float(g[j])) for j in o.tolist() if abs(g[j]) > 1e-6) for g, o in zip(grad, order)]


def invert_features(
    spec: "ActionSpec", context: Mapping[str, np.ndarray], targets: np.ndarray, low: np.ndarray, high: np.ndarray
) -> np.ndarray:
    """Parameters (m, p) within [low, high] whose parameter-driven features in ``context`` come
    nearest (least squares, Gauss-Newton with the exact Jacobian) to those of ``targets`` (m, w),
    training points' features: the same duration offset, say, in a context of another distance.
    Exact in one step for features affine in the parameters."""
    dims = list(spec.free_dims)
    m, p = targets.shape[0], len(spec.parameters)
    P = np.broadcast_to((low + high) / 2.0, (m, p)).copy()
    for name, j in ((f.parameter, k) for k, f in enumerate(spec.features) if f.parameter is not None):
        P[:, spec.parameter_names.index(name)] = targets[:, j]  # a parameter that is its own feature
    P = np.clip(P, low, high)
    goal = targets[:, dims]
    for _ in range(INVERT_STEPS):
        env = environment(spec, context, P)
        r = features(spec, env)[:, dims] - goal
        if not np.any(np.abs(r) > 1e-12):
            break
        J = feature_jacobian(spec, env)[:, dims, :]
        step = np.einsum("mpd,md->mp", np.linalg.pinv(J), r)
        P = np.clip(P - np.nan_to_num(step), low, high)
    return P


def feature_table(spec: "ActionSpec") -> list[dict[str, Any]]:
    """F's features as a model document lists them: name, expression, unit."""
    return [{"name": f.name, "expr": f.source, "unit": f.unit} for f in spec.features]
