"""What makes a parameterisation inadmissible before R and F are asked: parameters outside the
spec's bounds, and non-finite numbers (a relation's quantity, a feature, F's output) at run time.

Every verb that answers "accepted" (explain, check, predict, diagnose) reads these, so that
nothing outside the spec is accepted and no NaN reaches an answer: a non-finite F is reported
as F's prior (mean 0, std sqrt(C): what a GP predicts infinitely far from its data) with a
reason saying so. Pure numpy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .sparse import AnySuccessModel

__all__ = ["bounds_reasons", "finite_predict", "nonfinite_reason", "feature_reasons"]


def _number(v: float, unit: str) -> str:
    return f"{v:.4g}{f' {unit}' if unit else ''}"


def bounds_reasons(spec: Any, vector: np.ndarray) -> list[str]:
    """One reason per parameter of ``vector`` (p,) outside its bounds: "dx = -5 m is outside its
    bounds [-0.4, 0.4] m"."""
    return [
        f"{q.name} = {_number(float(v), q.unit)} is outside its bounds [{q.low:g}, {q.high:g}]{f' {q.unit}' if q.unit else ''}"
        for q, v in zip(spec.parameters, np.asarray(vector, dtype=float).tolist())
        if not q.low <= v <= q.high
    ]


def finite_predict(sm: "AnySuccessModel", X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """F's (mean, std) at feature rows X (m, w) and which rows gave finite values; a row whose
    input or output is not finite gets F's prior (mean 0, std sqrt(C)), never NaN."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    mean, std = np.zeros(X.shape[0]), np.full(X.shape[0], float(np.sqrt(getattr(sm, "constant", 1.0))))
    ok = np.isfinite(X).all(axis=1)
    if ok.any():
        with np.errstate(all="ignore"):
            m, s = sm.predict(X[ok])
        fine = np.isfinite(m) & np.isfinite(s)
        rows = np.flatnonzero(ok)
        mean[rows[fine]], std[rows[fine]] = m[fine], s[fine]
        ok[rows[~fine]] = False
    return mean, std, ok


def nonfinite_reason(spec: Any, features: np.ndarray) -> str:
    """Why F could not be asked at a feature vector (w,): the features that are not finite, or
    F's own overflow (inputs so far out that its kernel is not finite)."""
    bad = [f.name for f, v in zip(spec.features, np.asarray(features, dtype=float).tolist()) if not np.isfinite(v)]
    if bad:
        return f"feature {', '.join(bad)} is not a finite number here: F cannot be asked"
    return "F's prediction is not a finite number here (far outside its data): F's prior is given"


def feature_reasons(spec: Any, features: np.ndarray) -> list[str]:
    """The reason of :func:`nonfinite_reason` where some feature is not finite, else none."""
    x = np.asarray(features, dtype=float)
    return [] if np.isfinite(x).all() else [nonfinite_reason(spec, x)]
