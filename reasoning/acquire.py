"""Active acquisition of training executions (the paper's future work, Sec. IV-C).

Algorithm 1 executes the teacher's episodes at random around the estimated handle box or the
optimal pull duration. ``active`` acquisition instead executes, among candidate parameters of the
next episode, the one where F's optimistic success is highest (GP-UCB: mean + kappa * std), among
the *safe* candidates only: those whose upper confidence bound of severe-failure risk, from a
second GP fitted to the ``severe`` labels, stays below ``max_risk`` (safe exploration, after
SafeOpt's use of a confidence bound on the constraint). F and the severity GP are refitted to the
experiences so far; hyperparameters are re-optimised every few episodes and otherwise reused
(conditioning on new data is one Cholesky factorisation). Pure functions over numpy arrays.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from rules.errors import InputError

from .success import SuccessModel, fit_success_model

__all__ = ["AcquisitionSettings", "AcquisitionModels", "Scores", "CRITERIA", "ACQUISITIONS", "fit_acquisition_models", "condition", "cap_length_scales",
           "DEFAULT_CRITERION", "DEFAULT_KAPPA", "default_settings", "criterion_at",
           "score_candidates", "select", "why"]

Criterion = Literal["ucb", "straddle", "std", "alternate"]
CRITERIA: tuple[str, ...] = ("ucb", "straddle", "std", "alternate")
ACQUISITIONS: tuple[str, ...] = ("random", "active")
# Measured (README, bench_active.py): for a free action the same parameters serve every context,
# so learning F's boundary pays (straddle); for a constrained action each episode must find a
# success for its own constraint, and straddle's F ~ 1/2 points leave F below tau (ucb).
DEFAULT_CRITERION: dict[str, str] = {"free": "straddle", "constrained": "ucb"}
DEFAULT_KAPPA: dict[str, float] = {"free": 2.0, "constrained": 1.0}  # straddle's usual 1.96 ~ 2: measured better on the fridge


@dataclass(frozen=True)
class AcquisitionSettings:
    """How ``active`` picks the next execution; validated on construction (errors name the field).
    :func:`default_settings` gives the measured default per action kind.

    ``criterion``: ``ucb`` (mean + kappa std: likely successes where F is unsure), ``straddle``
    (kappa std - |mean - 1/2|: F's boundary) or ``std`` (F's uncertainty alone). A candidate is
    safe when risk_mean + risk_kappa * risk_std <= max_risk. The first ``bootstrap`` episodes are
    random; hyperparameters are re-optimised every ``refit_every`` episodes. For ranking, F's
    length scales are capped at ``length_scale_cap`` times the candidates' range per dimension
    (0: no cap), so that a dimension F has not yet seen matter (a huge length scale: F flat)
    still counts as unexplored (:func:`cap_length_scales`)."""

    criterion: Criterion = "straddle"
    kappa: float = 1.0
    max_risk: float = 0.25
    risk_kappa: float = 1.0
    bootstrap: int = 5
    refit_every: int = 5
    candidates: int = 512
    length_scale_cap: float = 0.25

    def __post_init__(self) -> None:
        if self.criterion not in CRITERIA:
            raise InputError(f"criterion must be one of {', '.join(CRITERIA)}, got {self.criterion!r}", field="criterion")
        for name in ("kappa", "max_risk", "risk_kappa", "length_scale_cap"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
                raise InputError(f"{name} must be a finite number >= 0, got {v!r}", field=name)
        for name in ("bootstrap", "refit_every", "candidates"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InputError(f"{name} must be an integer >= 1, got {v!r}", field=name)


def default_settings(kind: str) -> AcquisitionSettings:
    """The default settings for an action of ``kind`` (``free`` or ``constrained``)."""
    return AcquisitionSettings(criterion=DEFAULT_CRITERION.get(kind, "straddle"), kappa=DEFAULT_KAPPA.get(kind, 1.0))  # type: ignore[arg-type]


@dataclass(frozen=True)
class AcquisitionModels:
    """F (success GP) and the severity GP (None until a severe failure was seen) on the same X."""

    success: SuccessModel
    severity: SuccessModel | None


@dataclass(frozen=True)
class Scores:
    """Per candidate (m,): F's mean and std, the severe risk's mean and std, safety, criterion."""

    f_mean: np.ndarray
    f_std: np.ndarray
    risk_mean: np.ndarray
    risk_std: np.ndarray
    safe: np.ndarray
    score: np.ndarray


def condition(previous: SuccessModel, X: np.ndarray, y: np.ndarray) -> SuccessModel:
    """The GP with ``previous``'s hyperparameters conditioned on (X, y): no optimisation."""
    return SuccessModel(X, y, previous.constant, previous.length_scale, previous.noise, float("nan"), previous.noise_learned)


def _gp(X: np.ndarray, y: np.ndarray, previous: SuccessModel | None, refit: bool, seed: int) -> SuccessModel:
    if previous is not None and not refit:
        return condition(previous, X, y)
    return fit_success_model(X, y, random_state=seed, restarts=0)


def fit_acquisition_models(X: np.ndarray, success: np.ndarray, severe: np.ndarray, *, previous: AcquisitionModels | None = None,
                           refit: bool = True, seed: int = 0) -> AcquisitionModels:
    """F on the success labels and a severity GP on the severe labels (0/1) at features X (n, w).

    With ``refit`` False and ``previous`` given, the previous hyperparameters are reused."""
    X = np.asarray(X, dtype=float)
    success = np.asarray(success, dtype=float)
    severe = np.asarray(severe, dtype=float)
    if X.ndim != 2 or success.shape != (X.shape[0],) or severe.shape != (X.shape[0],) or X.shape[0] == 0:
        raise InputError("X (n, w), success (n,) and severe (n,) must have matching shapes with n >= 1", field="experiences")
    f = _gp(X, success, None if previous is None else previous.success, refit, seed)
    s = None
    if severe.any():
        prev_s = None if previous is None else previous.severity
        s = _gp(X, severe, prev_s, refit or prev_s is None, seed)
    return AcquisitionModels(f, s)


def cap_length_scales(model: SuccessModel, cap: np.ndarray) -> SuccessModel:
    """F with length scales min(l, cap) per dimension (cap 0 or inf: unchanged), conditioned on
    the same data: where F never saw a dimension matter, its std then grows away from the data."""
    cap = np.asarray(cap, dtype=float)
    ls = np.where((cap > 0) & np.isfinite(cap), np.minimum(model.length_scale, cap), model.length_scale)
    if np.array_equal(ls, model.length_scale):
        return model
    return SuccessModel(model.X, model.y, model.constant, ls, model.noise, float("nan"), model.noise_learned)


def criterion_at(settings: AcquisitionSettings, episode: int) -> str:
    """The criterion for the ``episode``-th execution: ``alternate`` is ucb on even, straddle on odd ones."""
    if settings.criterion == "alternate":
        return "ucb" if episode % 2 == 0 else "straddle"
    return settings.criterion


def score_candidates(models: AcquisitionModels, Xc: np.ndarray, settings: AcquisitionSettings, episode: int = 0) -> Scores:
    """The acquisition criterion and the safety verdict at candidate features Xc (m, w), batched
    (F's length scales capped by the candidates' range, see AcquisitionSettings)."""
    Xc = np.atleast_2d(np.asarray(Xc, dtype=float))
    f = models.success
    if settings.length_scale_cap > 0 and Xc.shape[0] > 1:
        f = cap_length_scales(f, settings.length_scale_cap * np.ptp(Xc, axis=0))
    f_mean, f_std = f.predict(Xc)
    if models.severity is None:  # no severe failure seen: nothing to avoid yet
        r_mean = r_std = np.zeros(Xc.shape[0])
    else:
        r_mean, r_std = models.severity.predict(Xc)
    safe = r_mean + settings.risk_kappa * r_std <= settings.max_risk
    criterion = criterion_at(settings, episode)
    if criterion == "ucb":
        score = f_mean + settings.kappa * f_std
    elif criterion == "straddle":
        score = settings.kappa * f_std - np.abs(f_mean - 0.5)
    else:
        score = f_std
    return Scores(f_mean, f_std, r_mean, r_std, safe, score)


def select(scores: Scores, count: int = 1, risk_kappa: float = 1.0) -> np.ndarray:
    """Indices of the ``count`` best safe candidates by the criterion, best first; where fewer are
    safe, the rest are the least risky (by the risk's upper confidence bound)."""
    n = scores.score.shape[0]
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= n:
        raise InputError(f"count must be an integer in [1, {n}], got {count!r}", field="count")
    safe = np.flatnonzero(scores.safe)
    best = safe[np.argsort(-scores.score[safe], kind="stable")][:count]
    if best.size < count:
        rest = np.flatnonzero(~scores.safe)
        ub = scores.risk_mean[rest] + risk_kappa * scores.risk_std[rest]
        best = np.concatenate([best, rest[np.argsort(ub, kind="stable")][: count - best.size]])
    return best


def why(scores: Scores, i: int, settings: AcquisitionSettings, episode: int = 0) -> str:
    """One line saying why candidate ``i`` is worth executing next (criterion, F, severe risk)."""
    m, s = float(scores.f_mean[i]), float(scores.f_std[i])
    rm, rs = float(scores.risk_mean[i]), float(scores.risk_std[i])
    head = {"ucb": f"F may succeed here: {m:.2f} ± {s:.2f} (optimistic {m + settings.kappa * s:.2f})",
            "straddle": f"F's boundary: F = {m:.2f} ± {s:.2f}",
            "std": f"F is uncertain here: std {s:.2f} (mean {m:.2f})"}[criterion_at(settings, episode)]
    risk = f"predicted severe risk {rm:.2f} ± {rs:.2f}"
    if bool(scores.safe[i]):
        return f"{head}; {risk} (safe: at most {settings.max_risk:g})"
    return f"{head}; {risk}: no safer candidate found (limit {settings.max_risk:g})"
