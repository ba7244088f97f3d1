"""The severity model S of M = (R, F, S): a GP on the severe-failure labels over F's features.

F learns success against everything else, so a grasp that slips and one that breaks a finger
count the same to it. S is fitted to the 0/1 ``severe`` labels of the same experiences (the GP
that active acquisition fits, :func:`execplain.reasoning.acquire.fit_acquisition_models`); a
candidate's *severe risk* is S's posterior mean clipped to [0, 1] (1 where it is not finite: an
unknown risk is not a small one). A model learned from experiences without a severe failure has
no S and samples exactly as before. Pure numpy over arrays.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from execplain.rules.errors import InputError
from execplain.rules.experiences import is_number

from .sparse import EXACT_MAX, fit_success

if TYPE_CHECKING:
    from .sparse import AnySuccessModel

__all__ = [
    "DEFAULT_MAX_SEVERE_RISK",
    "SEVERE_RISK",
    "NEIGHBOURS",
    "fit_severity_model",
    "severe_risk",
    "check_max_severe_risk",
    "severe_neighbours",
    "risk_reason",
]

DEFAULT_MAX_SEVERE_RISK = 0.25  # guided's bound: active acquisition's max_risk, one vocabulary for "safe enough"
SEVERE_RISK = "severe risk above max_severe_risk"  # the by_literal key of candidates refused for it
NEIGHBOURS = 4  # explanations count the severe failures among this many nearest executions


def fit_severity_model(
    X: np.ndarray, severe: np.ndarray, *, random_state: int = 0, max_exact: int | None = None
) -> "AnySuccessModel | None":
    """S = GP(X, severe) on F's features X (n, w) and 0/1 severe labels (n,), or None where no
    experience failed severely (there is nothing to learn; the model then has no S)."""
    severe = np.asarray(severe, dtype=float)
    if not severe.any():
        return None
    model, _ = fit_success(np.asarray(X, dtype=float), severe, noise=None, random_state=random_state, max_exact=max_exact or EXACT_MAX)
    return model


def severe_risk(model: "AnySuccessModel", X: np.ndarray) -> np.ndarray:
    """Predicted severe risk at feature rows X (m, w): S's mean clipped to [0, 1]; 1 where a row
    or S's value there is not finite."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    out = np.ones(X.shape[0])
    finite = np.isfinite(X).all(axis=1)
    if finite.all() and np.abs(X).max(initial=0.0) < 1e100:  # the common case: nothing can overflow
        mean = model.predict_mean(X)
        return np.where(np.isfinite(mean), np.clip(mean, 0.0, 1.0), 1.0)
    if finite.any():
        with np.errstate(all="ignore"):
            mean = model.predict_mean(X[finite])
        out[finite] = np.where(np.isfinite(mean), np.clip(mean, 0.0, 1.0), 1.0)
    return out


def check_max_severe_risk(value: Any, *, optional: bool = True) -> float | None:
    """A severe-risk bound: a number in [0, 1] (None: no bound, where ``optional``); an
    InputError naming max_severe_risk otherwise."""
    if value is None and optional:
        return None
    if not is_number(value) or not 0.0 <= float(value) <= 1.0:
        raise InputError(f"must be a number within [0, 1]{' or null' if optional else ''}, got {value!r}", field="max_severe_risk")
    return float(value)


def severe_neighbours(model: "AnySuccessModel", x: np.ndarray, k: int = NEIGHBOURS) -> tuple[int, int] | None:
    """(severe failures, executions) among the ``k`` experiences nearest to feature vector x (w,)
    in S's length scales; None where S does not hold its labels (a sparse S)."""
    y = getattr(model, "y", None)
    if not isinstance(y, np.ndarray) or y.shape != (model.X.shape[0],) or not np.isfinite(x).all():
        return None
    with np.errstate(all="ignore"):
        d = np.sum(((model.X - np.asarray(x, dtype=float)[None, :]) / model.length_scale[None, :]) ** 2, axis=1)
    near = np.argsort(d, kind="stable")[: min(k, d.size)]
    return int(np.count_nonzero(y[near] > 0.5)), int(near.size)


def risk_reason(risk: float, bound: float, neighbours: tuple[int, int] | None) -> str:
    """The sentence for a refusal by risk: "predicted severe risk 0.62 above max_severe_risk 0.25
    (3 of the 4 nearest executions the robot tried failed severely)"."""
    near = ""
    if neighbours is not None:
        n_severe, n = neighbours
        near = f" ({n_severe} of the {n} nearest executions the robot tried failed severely)"
    return f"predicted severe risk {risk:.2f} above max_severe_risk {bound:g}{near}"
