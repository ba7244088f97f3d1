"""How ``guided`` ranks its candidates: F's worst mean nearby, and where F has data.

Within each group of candidates the winner is the one with the best robust score: F's mean at
the candidate and half a length scale away along each free parameter (each clipped to 1), the
worst of them, less F's std bound at the candidate. Next to the edge of a success region F falls
off within half a length scale, so a candidate there (where a small execution error fails) loses
to one inside. The first guided ranked by min(F(x), 1) - std alone (``robust_step=0``).

Where guided keeps to the range the robot tried, a stencil point beyond that range counts F's
prior there (0: no evidence of success), and each step is at most a quarter of the range: a
candidate at the edge of what was tried loses to one inside it, as one at the edge of F's
success region does.

Candidates outside the range the robot tried (per parameter, or per parameter-driven feature) do
not compete: there F's mean is extrapolation over its length scale, not experience. A parameter
the data hardly varied is held to the little it was tried over: absence of evidence is never
permission (exploring beyond the data is active acquisition's job, under its risk bound).

Pure numpy over candidate arrays; F is screened in float32 (``screen``), whose values can differ
in the last bit with the batch a row is screened in, as for the first guided's ranking.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .resolution import SCORE_RESOLUTION, decision_keys, first_best

if TYPE_CHECKING:
    from .sparse import AnySuccessModel as SuccessModel

__all__ = [
    "ROBUST_STEP",
    "BOUND_KERNEL_TERMS",
    "robust_steps",
    "robust_score",
    "stencil_worst",
    "data_range",
    "outside_data",
    "outside_range",
    "outside_features",
    "best_of_groups",
    "Box",
]

ROBUST_STEP = 0.5  # guided ranks by F's worst mean within this many length scales along each free parameter
BOUND_KERNEL_TERMS = 50_000  # from this many candidate x training-point terms per batch, score the stencil only where it can win


def robust_steps(sm: "SuccessModel", width: np.ndarray, dims: list[int], step: float, data_width: np.ndarray | None = None) -> np.ndarray:
    """Per feature (w,), how far :func:`robust_score` looks along it: ``step`` of F's length scale
    for the free parameters ``dims`` (capped at a quarter of their range ``width``, like the
    proposal; a flat dimension's length scale can be 60 m, and at a quarter of ``data_width``,
    the range the robot tried, where given), 0 elsewhere (constraints are given, not executed)."""
    steps = np.zeros(sm.X.shape[1])
    steps[dims] = np.minimum(step * sm.length_scale[dims], width / 4.0)
    if data_width is not None:
        steps[dims] = np.minimum(steps[dims], np.asarray(data_width, dtype=float) / 4.0)
    return steps


Box = tuple[np.ndarray, np.ndarray]  # per feature (w,) the lowest and highest value the robot tried (-inf/inf: unbounded)


def _beyond(points: np.ndarray, box: Box | None) -> np.ndarray | None:
    """Rows of ``points`` (m, w) outside ``box`` (None: no box)."""
    if box is None:
        return None
    return np.asarray(((points < box[0]) | (points > box[1])).any(axis=1))


def stencil_worst(sm: "SuccessModel", x: np.ndarray, steps: np.ndarray, box: Box | None = None) -> np.ndarray:
    """min over x +- steps_j (each feature with a non-zero step) of F's screened mean clipped to 1,
    per candidate (m,); +inf without steps. One screen call for the whole stencil. ``steps`` (d, w)
    gives the moves as rows (mixed features: one parameter's step moves several features). A
    stencil point outside ``box`` (the range the robot tried) counts 0, F's prior."""
    m = x.shape[0]
    if steps.ndim == 2:
        moves = steps[np.flatnonzero(np.abs(steps).sum(axis=1) > 0)]
        if moves.shape[0] == 0 or m == 0:
            return np.full(m, np.inf)
        both = np.concatenate([-moves, moves])  # (2d, w)
        pts = (x[None] + both[:, None, :]).reshape(-1, x.shape[1])
        mean_all = np.minimum(sm.screen_mean(pts), 1.0)
        if (out := _beyond(pts, box)) is not None:
            mean_all = np.where(out, 0.0, mean_all)
        return mean_all.reshape(-1, m).min(axis=0)
    moved = np.flatnonzero(steps)
    if moved.size == 0 or m == 0:
        return np.full(m, np.inf)
    stencil = np.repeat(x[None], 2 * moved.size, axis=0)  # (2d, m, w): -/+ step per moved feature
    k = np.arange(moved.size)
    stencil[2 * k, :, moved] -= steps[moved][:, None]
    stencil[2 * k + 1, :, moved] += steps[moved][:, None]
    pts = stencil.reshape(-1, x.shape[1])
    mean_all = np.minimum(sm.screen_mean(pts), 1.0)
    if (out := _beyond(pts, box)) is not None:
        mean_all = np.where(out, 0.0, mean_all)
    return mean_all.reshape(-1, m).min(axis=0)


def _robust(top: np.ndarray, worst: np.ndarray, std: np.ndarray) -> np.ndarray:
    """The robust score from F's clipped mean at x, the stencil's worst and F's std bound at x."""
    return np.minimum(top, worst) - std


def robust_score(sm: "SuccessModel", x: np.ndarray, steps: np.ndarray, box: "Box | None" = None) -> tuple[np.ndarray, np.ndarray]:
    """(F's screened mean at x, guided's ranking score) for candidates x (m, w): the worst of F's
    clipped means at x and on its stencil (0 beyond ``box``), less F's std bound at x (all steps
    0: the first guided's min(F(x), 1) - std)."""
    mean, std_ub = sm.screen(x)
    return mean, _robust(np.minimum(mean, 1.0), stencil_worst(sm, x, steps, box), std_ub)


def data_range(sm: "SuccessModel", dims: list[int], width: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """Per free parameter (or parameter-driven feature) in ``dims``, the range candidates must keep
    to: the lowest and highest value among every experience F conditions on (:meth:`data_bounds`),
    however narrow (a parameter the robot barely varied is held to what it tried). None where the
    model does not know its data's range (a sparse F saved before it was recorded). ``width`` is
    accepted for older callers and not used."""
    bounds = sm.data_bounds()
    if bounds is None:
        return None
    return bounds[0][dims].astype(float), bounds[1][dims].astype(float)


def outside_data(spec: Any, sm: "SuccessModel", values: Sequence[float]) -> list[dict[str, Any]]:
    """The parameters of one parameter vector (spec order) that lie within their bounds but outside
    :func:`data_range`: ``{"parameter", "value", "low", "high"}`` each, where guided would not
    sample them (explanations, fixes and corrections say so). A spec without mixed features: with
    them the range is over features, which need the context (:func:`execplain.reasoning.explain.outside_model_data`)."""
    return outside_range(spec, values, data_range(sm, list(spec.parameter_dims)))


def outside_range(spec: Any, values: Sequence[float], rng: tuple[np.ndarray, np.ndarray] | None) -> list[dict[str, Any]]:
    """:func:`outside_data` with the data range given (a model's plan holds it: :attr:`execplain.reasoning.plan.SamplingPlan.data_range`)."""
    if rng is None:
        return []
    return [
        {"parameter": q.name, "value": float(v), "low": float(a), "high": float(b)}
        for q, v, a, b in zip(spec.parameters, values, *rng)
        if q.low <= v <= q.high and not a <= v <= b
    ]


def outside_features(spec: Any, x: Sequence[float], dims: Sequence[int], rng: tuple[np.ndarray, np.ndarray] | None) -> list[dict[str, Any]]:
    """:func:`outside_range` for a spec with mixed features: F's parameter-driven features ``dims``
    of one feature vector x (w,) outside their training range, each named by the feature
    (``{"parameter": feature name, "value", "low", "high"}``)."""
    if rng is None:
        return []
    return [
        {"parameter": spec.features[d].name, "value": float(x[d]), "low": float(a), "high": float(b)}
        for d, a, b in zip(dims, *rng)
        if not a <= x[d] <= b
    ]


def _contest(
    sm: "SuccessModel",
    x: np.ndarray,
    score: np.ndarray,
    reach: np.ndarray,
    top: np.ndarray,
    std: np.ndarray,
    steps: np.ndarray,
    groups: int,
    size: int,
    box: Box | None = None,
) -> np.ndarray:
    """Robust scores where they can change a group's winner, plain ones elsewhere: the robust
    score is at most the plain one (min(mean, 1) - std), so after each group's plain leader only
    candidates whose plain score reaches the leader's robust score need their stencil. The
    winners are those of scoring every candidate, at a fraction of the stencil evaluations.
    ``reach``: candidates whose F reaches tau; ``top``: F's clipped mean; ``std``: its bound."""
    out = score.copy()
    plain = np.where(reach, score, -np.inf)
    lead = np.arange(groups) * size + first_best(plain, groups, size, SCORE_RESOLUTION)
    lead = lead[reach[lead]]
    if lead.size == 0:
        return out
    bound = np.full(groups, np.inf)
    bound[lead // size] = _robust(top[lead], stencil_worst(sm, x[lead], steps, box), std[lead])
    out[lead] = bound[lead // size]
    # a rival's plain key reaches the leader's robust key; any other's robust key lies below it
    rivals = np.flatnonzero(reach & (decision_keys(plain, SCORE_RESOLUTION) >= decision_keys(np.repeat(bound, size), SCORE_RESOLUTION)))
    rivals = rivals[~np.isin(rivals, lead)]
    if rivals.size:
        out[rivals] = _robust(top[rivals], stencil_worst(sm, x[rivals], steps, box), std[rivals])
    return out


def best_of_groups(
    sm: "SuccessModel", x: np.ndarray, ok: np.ndarray, tau: float, groups: int, size: int, steps: np.ndarray, box: Box | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """guided: per group of ``size`` candidates the one R accepts (``ok``) with the best robust
    score, if F's exact mean there reaches tau.

    F is screened on ``ok`` candidates only (float32 means, an upper bound of the std); a group
    where no candidate's screened mean reaches tau offers its highest mean, which then fails the
    exact (float64) check. ``box``: the range the robot tried, per feature (the stencil counts F's
    prior beyond it). Returns (chosen, below_tau, outranked)."""
    n = x.shape[0]
    f, score = np.full((2, n), -np.inf)
    idx = np.flatnonzero(ok)
    if idx.size:
        mean, std_ub = sm.screen(x[idx])
        f[idx] = mean
        on = mean >= tau
        top = np.minimum(mean, 1.0)
        score[idx] = np.where(on, top - std_ub, -1e9 + mean)
        if steps.any():
            if idx.size * sm.X.shape[0] >= BOUND_KERNEL_TERMS:  # many candidates or a large F: the stencil where it can win
                reach = np.zeros(n, dtype=bool)
                reach[idx] = on
                std = np.zeros(n)
                std[idx] = std_ub
                score = _contest(sm, x, score, reach, np.minimum(f, 1.0), std, steps, groups, size, box)
            elif on.any():  # few: one stencil call for all (fewer numpy calls; the same winners)
                score[idx[on]] = _robust(top[on], stencil_worst(sm, x[idx[on]], steps, box), std_ub[on])
    best = first_best(score, groups, size, SCORE_RESOLUTION)  # ties within the resolution: the group's first
    rows = np.arange(groups) * size + best
    cand = rows[np.isfinite(f[rows])]
    chosen = np.zeros(n, dtype=bool)
    if cand.size:
        exact = np.clip(sm.predict_mean(x[cand]), 0.0, 1.0)
        f[cand] = exact
        chosen[cand[exact >= tau]] = True
    lost = ok & ~chosen
    below = lost & (f < tau)
    return chosen, below, lost & ~below
