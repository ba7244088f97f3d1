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

from execplain.rules.errors import InputError

from .success import SuccessModel, fit_success_model, lower_solve

__all__ = [
    "AcquisitionSettings",
    "AcquisitionModels",
    "Scores",
    "CRITERIA",
    "ACQUISITIONS",
    "fit_acquisition_models",
    "condition",
    "cap_length_scales",
    "DEFAULT_CRITERION",
    "DEFAULT_KAPPA",
    "default_settings",
    "criterion_at",
    "kappa_at",
    "STRADDLE_LEVEL",
    "STAGED_TAU",
    "score_candidates",
    "select",
    "why",
    "expected_improvement",
    "ranking_model",
    "resolved_criterion",
    "criterion_score",
    "Batch",
    "select_batch",
    "DEFAULT_BOOTSTRAP",
    "DEFAULT_FRAME",
]

Criterion = Literal["ucb", "straddle", "std", "alternate", "ei", "staged"]
CRITERIA: tuple[str, ...] = ("ucb", "straddle", "std", "alternate", "ei", "staged")
ACQUISITIONS: tuple[str, ...] = ("random", "active")
# Measured (README, bench_active.py): for a free action the same parameters serve every context,
# so learning F's boundary pays (straddle); for a constrained action each episode must find a
# success for its own constraint, and straddle's F ~ 1/2 points leave F below tau (ucb).
DEFAULT_CRITERION: dict[str, str] = {"free": "straddle", "constrained": "ucb"}
DEFAULT_KAPPA: dict[str, float] = {"free": 2.0, "constrained": 1.0}  # straddle's usual 1.96 ~ 2: measured better on the fridge
# Measured (README): pulling's severe failures come mostly from the random bootstrap, and 2 random
# episodes before ucb gave the steadiest guided success over seeds 0-19 (5 for the handle grasps).
DEFAULT_BOOTSTRAP: dict[str, int] = {"free": 5, "constrained": 2}
# Measured (README): for pulling, ranking in the training sampler's frame (duration as the offset from
# the nominal pull time) gave the better median over seeds 0-19 and fewer severe failures.
DEFAULT_FRAME: dict[str, str] = {"free": "features", "constrained": "sampler"}
STRADDLE_LEVEL = 0.5  # straddle seeks F's 1/2 boundary (Bryan et al.'s level set)
STAGED_TAU = 0.5  # staged: ucb until F's best mean here reaches 1/2, then straddle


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
    still counts as unexplored (:func:`cap_length_scales`); with ``risk_cap`` the severity GP's
    length scales are capped alike (one severe duration then does not make every duration of
    that context severe). ``ei`` is the expected improvement over F's best mean among the
    candidates (for a constrained action: at the best duration for this context); ``staged`` is
    ucb until F's best mean here reaches 1/2 (STAGED_TAU), then straddle. ``frame`` ``sampler``
    asks the caller to rank in its training sampler's own frame (:func:`execplain.sim.active.sampler_frame`:
    a pull's duration as the offset from the nominal pull time) instead of F's features.

    Measured, not defaults (README): ``on_policy_from`` > 0 ranks, from
    that episode on, the current model M's own ``guided`` samples for the context instead of the
    training sampler's draws (test what the learned sampler would execute); ``front_margin``
    widens the grasp candidates' dx range towards the robot by that many metres; ``fit_restarts``:
    optimiser restarts of the acquisition's own GP refits. The schedule (:meth:`criterion_at`,
    :meth:`kappa_at`) and the levels ``straddle`` and ``staged`` use (:meth:`straddle_level`,
    :meth:`staged_threshold`) are methods, so that a bench script's variant can change them
    without options here that no production caller sets."""

    criterion: Criterion = "straddle"
    kappa: float = 1.0
    max_risk: float = 0.25
    risk_kappa: float = 1.0
    bootstrap: int = 5
    refit_every: int = 5
    candidates: int = 512
    length_scale_cap: float = 0.25
    risk_cap: bool = False
    frame: Literal["features", "sampler"] = "features"
    on_policy_from: int = 0
    front_margin: float = 0.0
    fit_restarts: int = 0

    def __post_init__(self) -> None:
        if self.criterion not in CRITERIA:
            raise InputError(f"criterion must be one of {', '.join(CRITERIA)}, got {self.criterion!r}", field="criterion")
        for name in ("kappa", "max_risk", "risk_kappa", "length_scale_cap", "front_margin"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
                raise InputError(f"{name} must be a finite number >= 0, got {v!r}", field=name)
        if self.frame not in ("features", "sampler"):
            raise InputError(f"frame must be features or sampler, got {self.frame!r}", field="frame")
        if not isinstance(self.risk_cap, bool):
            raise InputError(f"risk_cap must be true or false, got {self.risk_cap!r}", field="risk_cap")
        for name in ("on_policy_from", "fit_restarts"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise InputError(f"{name} must be an integer >= 0, got {v!r}", field=name)
        for name in ("bootstrap", "refit_every", "candidates"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InputError(f"{name} must be an integer >= 1, got {v!r}", field=name)

    def criterion_at(self, episode: int) -> str:
        """The criterion for the ``episode``-th execution: ``alternate`` is ucb on even, straddle on odd ones."""
        if self.criterion == "alternate":
            return "ucb" if episode % 2 == 0 else "straddle"
        return self.criterion

    def kappa_at(self, episode: int) -> float:
        """The criterion's weight of F's std for the ``episode``-th execution."""
        return self.kappa

    def straddle_level(self) -> float:
        """The success level whose boundary ``straddle`` seeks (kappa std - |mean - level|)."""
        return STRADDLE_LEVEL

    def staged_threshold(self) -> float:
        """F's best mean from which ``staged`` turns from ucb to straddle."""
        return STAGED_TAU


def default_settings(kind: str) -> AcquisitionSettings:
    """The default settings for an action of ``kind`` (``free`` or ``constrained``)."""
    return AcquisitionSettings(
        criterion=DEFAULT_CRITERION.get(kind, "straddle"),  # type: ignore[arg-type]
        kappa=DEFAULT_KAPPA.get(kind, 1.0),
        bootstrap=DEFAULT_BOOTSTRAP.get(kind, 5),
        frame=DEFAULT_FRAME.get(kind, "features"),  # type: ignore[arg-type]
    )


@dataclass(frozen=True)
class AcquisitionModels:
    """F (success GP) and the severity GP (None until a severe failure was seen) on the same X."""

    success: SuccessModel
    severity: SuccessModel | None


@dataclass(frozen=True)
class Scores:
    """Per candidate (m,): F's mean and std, the severe risk's mean and std, safety, criterion
    value; ``criterion``: the single-point criterion that gave it (``alternate``/``staged`` resolved)."""

    f_mean: np.ndarray
    f_std: np.ndarray
    risk_mean: np.ndarray
    risk_std: np.ndarray
    safe: np.ndarray
    score: np.ndarray
    criterion: str = ""

    def take(self, index: np.ndarray) -> "Scores":
        """The scores of the candidates at ``index`` only (same criterion)."""
        return Scores(
            self.f_mean[index],
            self.f_std[index],
            self.risk_mean[index],
            self.risk_std[index],
            self.safe[index],
            self.score[index],
            self.criterion,
        )


def condition(previous: SuccessModel, X: np.ndarray, y: np.ndarray) -> SuccessModel:
    """The GP with ``previous``'s hyperparameters conditioned on (X, y): no optimisation."""
    return SuccessModel(X, y, previous.constant, previous.length_scale, previous.noise, float("nan"), previous.noise_learned)


def _gp(X: np.ndarray, y: np.ndarray, previous: SuccessModel | None, refit: bool, seed: int, restarts: int) -> SuccessModel:
    if previous is not None and not refit:
        return condition(previous, X, y)
    return fit_success_model(X, y, random_state=seed, restarts=restarts)


def fit_acquisition_models(
    X: np.ndarray,
    success: np.ndarray,
    severe: np.ndarray,
    *,
    previous: AcquisitionModels | None = None,
    refit: bool = True,
    seed: int = 0,
    restarts: int = 0,
) -> AcquisitionModels:
    """F on the success labels and a severity GP on the severe labels (0/1) at features X (n, w).

    With ``refit`` False and ``previous`` given, the previous hyperparameters are reused;
    ``restarts``: optimiser restarts of a refit (fit_success_model's)."""
    X = np.asarray(X, dtype=float)
    success = np.asarray(success, dtype=float)
    severe = np.asarray(severe, dtype=float)
    if X.ndim != 2 or success.shape != (X.shape[0],) or severe.shape != (X.shape[0],) or X.shape[0] == 0:
        raise InputError("X (n, w), success (n,) and severe (n,) must have matching shapes with n >= 1", field="experiences")
    f = _gp(X, success, None if previous is None else previous.success, refit, seed, restarts)
    s = None
    if severe.any():
        prev_s = None if previous is None else previous.severity
        s = _gp(X, severe, prev_s, refit or prev_s is None, seed, restarts)
    return AcquisitionModels(f, s)


def cap_length_scales(model: SuccessModel, cap: np.ndarray) -> SuccessModel:
    """F with length scales min(l, cap) per dimension (cap 0 or inf: unchanged), conditioned on
    the same data: where F never saw a dimension matter, its std then grows away from the data."""
    cap = np.asarray(cap, dtype=float)
    ls = np.where((cap > 0) & np.isfinite(cap), np.minimum(model.length_scale, cap), model.length_scale)
    if np.array_equal(ls, model.length_scale):
        return model
    return SuccessModel(model.X, model.y, model.constant, ls, model.noise, float("nan"), model.noise_learned)


def kappa_at(settings: AcquisitionSettings, episode: int) -> float:
    """The criterion's weight of F's std for the ``episode``-th execution (:meth:`AcquisitionSettings.kappa_at`)."""
    return settings.kappa_at(episode)


def criterion_at(settings: AcquisitionSettings, episode: int) -> str:
    """The criterion for the ``episode``-th execution (:meth:`AcquisitionSettings.criterion_at`)."""
    return settings.criterion_at(episode)


def ranking_model(success: SuccessModel, Xc: np.ndarray, settings: AcquisitionSettings) -> SuccessModel:
    """A GP as the criterion sees it at candidates Xc (m, w): length scales capped at
    ``length_scale_cap`` times the candidates' range per dimension (:func:`cap_length_scales`)."""
    if settings.length_scale_cap <= 0 or Xc.shape[0] < 2:
        return success
    return cap_length_scales(success, settings.length_scale_cap * np.ptp(Xc, axis=0))


def resolved_criterion(settings: AcquisitionSettings, episode: int, f_mean: np.ndarray) -> str:
    """The single-point criterion used for this episode's candidates (``alternate`` by episode,
    ``staged`` by F's best mean among them: ucb until it reaches the settings' staged threshold, then straddle)."""
    criterion = criterion_at(settings, episode)
    if criterion == "staged":
        return "straddle" if f_mean.size and float(f_mean.max()) >= settings.staged_threshold() else "ucb"
    return criterion


def criterion_score(criterion: str, f_mean: np.ndarray, f_std: np.ndarray, kappa: float, best: float, level: float = 0.5) -> np.ndarray:
    """The criterion's value (m,) from F's mean and std; ``best``: the incumbent of ``ei``;
    ``level``: the success level whose boundary ``straddle`` seeks."""
    if criterion == "ucb":
        return f_mean + kappa * f_std
    if criterion == "straddle":
        return kappa * f_std - np.abs(f_mean - level)
    if criterion == "ei":
        return expected_improvement(f_mean, f_std, best)
    return f_std


def score_candidates(models: AcquisitionModels, Xc: np.ndarray, settings: AcquisitionSettings, episode: int = 0) -> Scores:
    """The acquisition criterion and the safety verdict at candidate features Xc (m, w), batched
    (F's length scales capped by the candidates' range, see AcquisitionSettings)."""
    Xc = np.atleast_2d(np.asarray(Xc, dtype=float))
    f = ranking_model(models.success, Xc, settings)
    f_mean, f_std = f.predict(Xc)
    if models.severity is None:  # no severe failure seen: nothing to avoid yet
        r_mean = r_std = np.zeros(Xc.shape[0])
    elif settings.risk_cap:  # the same cap: one severe duration does not make every duration of that context severe
        r_mean, r_std = ranking_model(models.severity, Xc, settings).predict(Xc)
    else:
        r_mean, r_std = models.severity.predict(Xc)
    safe = r_mean + settings.risk_kappa * r_std <= settings.max_risk
    criterion = resolved_criterion(settings, episode, f_mean)
    score = criterion_score(criterion, f_mean, f_std, kappa_at(settings, episode), float(f_mean.max()), settings.straddle_level())
    return Scores(f_mean, f_std, r_mean, r_std, safe, score, criterion)


def expected_improvement(mean: np.ndarray, std: np.ndarray, best: float) -> np.ndarray:
    """E[max(f - best, 0)] for f ~ N(mean, std^2) (m,): how much the success probability may rise
    above ``best`` (the incumbent, e.g. F's best mean for this context)."""
    from scipy.special import ndtr  # deferred: scipy.special loads only for this criterion

    s = np.maximum(std, 1e-12)
    z = (mean - best) / s
    return s * (z * ndtr(z) + np.exp(-0.5 * z * z) / np.sqrt(2 * np.pi))


def _check_count(count: object, n: int) -> None:
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= n:
        raise InputError(f"count must be an integer in [1, {n}], got {count!r}", field="count")


def select(scores: Scores, count: int = 1, risk_kappa: float = 1.0) -> np.ndarray:
    """Indices of the ``count`` best safe candidates by the criterion, best first; where fewer are
    safe, the rest are the least risky (by the risk's upper confidence bound)."""
    n = scores.score.shape[0]
    _check_count(count, n)
    safe = np.flatnonzero(scores.safe)
    best = safe[np.argsort(-scores.score[safe], kind="stable")][:count]
    if best.size < count:
        rest = np.flatnonzero(~scores.safe)
        ub = scores.risk_mean[rest] + risk_kappa * scores.risk_std[rest]
        best = np.concatenate([best, rest[np.lexsort((ub, scores.risk_mean[rest]))][: count - best.size]])
    return best


@dataclass(frozen=True)
class Batch:
    """A greedy batch: candidate indices in pick order and F's std at each pick given the earlier ones."""

    index: np.ndarray
    std_given_earlier: np.ndarray


def select_batch(
    success: SuccessModel, Xc: np.ndarray, scores: Scores, settings: AcquisitionSettings, count: int, keys: np.ndarray | None = None
) -> Batch:
    """``count`` candidates for executing together: greedy by the criterion, each pick conditioning
    F on a fantasised outcome at the earlier picks (kriging believer: the outcome is F's mean, so
    the mean stays and the std shrinks by the posterior covariance with the picks), so that the
    batch does not cluster where one execution would already answer the question.

    ``success``: the model the scores came from (:func:`ranking_model`); safe candidates first, as
    in :func:`select`, then the least risky; no two picks share a row of ``keys`` (default Xc),
    e.g. the parameters. Vectorised over candidates: one rank-1 update per pick."""
    Xc = np.atleast_2d(np.asarray(Xc, dtype=float))
    m = Xc.shape[0]
    _check_count(count, m)
    keys = Xc if keys is None else np.asarray(keys, dtype=float).reshape(m, -1)
    _, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    n_distinct = int(inverse.max()) + 1
    if count > n_distinct:
        raise InputError(f"count must be at most the {n_distinct} distinct candidates, got {count}", field="count")
    V = lower_solve(success._L, success._kernel(Xc).T)  # type: ignore[attr-defined]
    var = np.maximum(success.constant - np.einsum("ij,ij->j", V, V), 0.0)
    U = np.zeros((count, m))
    available = np.ones(m, dtype=bool)
    ub = scores.risk_mean + settings.risk_kappa * scores.risk_std
    best_mean = float(scores.f_mean.max())
    picks, stds = np.empty(count, dtype=np.intp), np.empty(count)
    for t in range(count):
        pool = available & scores.safe
        if pool.any():
            score = criterion_score(
                scores.criterion or "ucb", scores.f_mean, np.sqrt(var), settings.kappa, best_mean, settings.straddle_level()
            )
            j = int(np.flatnonzero(pool)[np.argmax(score[pool])])
        else:  # nothing safe left: the least risky
            j = int(np.flatnonzero(available)[np.argmin(ub[available])])
        picks[t], stds[t] = j, np.sqrt(var[j])
        d = (Xc - Xc[j]) / success.length_scale
        cov = success.constant * np.exp(-0.5 * np.einsum("ij,ij->i", d, d)) - V.T @ V[:, j] - U[:t].T @ U[:t, j]
        U[t] = cov / np.sqrt(var[j] + success.noise)
        var = np.maximum(var - U[t] ** 2, 0.0)
        available &= inverse != inverse[j]
    return Batch(picks, stds)


def why(scores: Scores, i: int, settings: AcquisitionSettings, episode: int = 0) -> str:
    """One line saying why candidate ``i`` is worth executing next (criterion, F, severe risk)."""
    m, s = float(scores.f_mean[i]), float(scores.f_std[i])
    rm, rs = float(scores.risk_mean[i]), float(scores.risk_std[i])
    head = {
        "ucb": f"F may succeed here: {m:.2f} ± {s:.2f} (optimistic {m + settings.kappa * s:.2f})",
        "straddle": f"F's boundary: F = {m:.2f} ± {s:.2f}",
        "ei": f"F's success may rise most here: {m:.2f} ± {s:.2f} (expected improvement {float(scores.score[i]):.3f})",
        "std": f"F is uncertain here: std {s:.2f} (mean {m:.2f})",
    }[scores.criterion or criterion_at(settings, episode)]
    risk = f"predicted severe risk {rm:.2f} ± {rs:.2f}"
    if bool(scores.safe[i]):
        return f"{head}; {risk} (safe: at most {settings.max_risk:g})"
    return f"{head}; {risk}: no safer candidate found (limit {settings.max_risk:g})"
