"""Sampling execution parameters: the paper's Algorithm 2 (``r_plus``, ``r_minus``) and ``guided``.

Algorithm 2 (free action): pick a training point x_hat whose predicted success exceeds tau, draw
x ~ N(x_hat, std_GP(x_hat)), accept iff the preconditions of the context's mode hold (``r_plus``)
or without checking (``r_minus``). Constrained action: x_hat is restricted to the k nearest
training points to the constraint c and the constrained dimensions of x are fixed to c.

``guided`` (the default) asks F at the candidate itself: each sample is the best of a group of
candidates that clingo verifies and whose F reaches tau. "Best" is robust (:mod:`reasoning.ranking`):
F's worst mean at the candidate and half a length scale away along each free parameter, less
F's std, so that a grasp at the edge of the success region (where a small execution error fails)
loses to one inside it; and only candidates within the range of F's training data compete
(beyond it F's mean is extrapolation, not experience). ``robust_step=0`` and
``within_data=False`` give the first ``guided`` (F's mean less its std at the candidate alone).
The proposal spread is in the parameters' own units (:func:`proposal_spread`); for a constrained
action part of every group searches the free parameters directly given c (uniform within their
bounds).

Candidates are drawn and verified in batches from independent random streams (centre picks,
normal draws, uniform draws), each consumed in candidate order, so the result does not depend on
the batch size and equals the one-at-a-time loop: the first ``count`` accepted candidates (or
groups) in draw order, with exact rejection statistics.
"""
from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from rules.errors import InputError, SamplingError
from rules.experiences import is_number, parse_context
from rules.relations import environment, features, ground, ground_mode
from rules.vocabulary import Violation

from .grounding import ModelView
from .ranking import ROBUST_STEP, best_of_groups, data_range, robust_steps

if TYPE_CHECKING:
    from .sparse import AnySuccessModel as SuccessModel

__all__ = ["Sample", "Rejection", "SampleResult", "sample_parameters", "check_tau", "check_seed", "MAX_SEED", "candidate_centres", "proposal_spread",
           "METHODS", "DEFAULT_METHOD", "Method", "F_BELOW_TAU", "OUTRANKED", "BEYOND_DATA", "ROBUST_STEP", "f_drivers",
           "f_rejection_reason"]

MAX_COUNT = 100_000
MAX_TRACE = 10_000
Method = Literal["guided", "r_plus", "r_minus"]
METHODS: tuple[str, ...] = ("guided", "r_plus", "r_minus")
DEFAULT_METHOD: Method = "guided"
GROUP_SIZE = 16  # guided: candidates per returned sample (best of GROUP_SIZE by F) ...
GROUP_KERNEL_BUDGET = 3_000  # ... at most this many kernel terms per sample: best of 16 up to 187 training points, of 3 at 1,000
F_BELOW_TAU = "F below tau"
OUTRANKED = "outranked by a candidate F ranks higher"  # guided's ranking (reasoning.ranking): its robust score by default
BEYOND_DATA = "F's training data"  # guided: "dx below F's training data" (a parameter outside the range F was trained on)
SPREAD_MIN, SPREAD_MAX = 0.25, 1.0  # guided spread in length scales: certain F -> 1/4, uncertain F -> 1


@dataclass(frozen=True)
class Sample:
    """An accepted parameterisation with its mode and F's predicted success."""

    id: int
    parameters: dict[str, float]
    mode: str
    success_mean: float
    success_std: float

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "parameters": self.parameters, "mode": self.mode,
                "success_mean": self.success_mean, "success_std": self.success_std}


@dataclass(frozen=True)
class Rejection:
    """A rejected candidate: its id in draw order, parameters and why (literals, bounds or F).

    For a rejection by F, ``success_mean``/``success_std`` are F at the candidate and
    ``f_drivers`` the parameters that move F most per length scale, with the sign that raises it."""

    id: int
    parameters: dict[str, float]
    reasons: tuple[str, ...]
    violated: tuple[Violation, ...] = ()
    success_mean: float | None = None
    success_std: float | None = None
    f_drivers: tuple[tuple[str, float], ...] = ()

    def to_json(self) -> dict[str, Any]:
        success = None if self.success_mean is None else {  # rejected by F: its mean, std and what would raise it
            "mean": self.success_mean, "std": self.success_std,
            "drivers": [{"parameter": n, "gradient_per_length_scale": g} for n, g in self.f_drivers]}
        return {"id": self.id, "parameters": self.parameters, "reasons": list(self.reasons),
                "violated": [v.to_json() for v in self.violated], "success": success}


@dataclass(frozen=True)
class SampleResult:
    """Accepted parameters (count, p) with F's mean and std (None when not predicted), plus the
    rejection summary (literal -> count) over all candidates examined and, on request, the trace."""

    parameter_names: tuple[str, ...]
    parameters: np.ndarray
    success_mean: np.ndarray | None
    success_std: np.ndarray | None
    mode: str
    candidates: int
    rejected: int
    by_literal: dict[str, int]
    rejections: list[Rejection] = field(default_factory=list)
    verified: bool = True
    method: str = DEFAULT_METHOD
    tau: float = 0.5
    robust_step: float | None = None  # guided's ranking options (None for r_plus / r_minus)
    within_data: bool | None = None

    def rejection(self, candidate_id: int) -> Rejection:
        """The traced rejection of candidate ``candidate_id`` (ids count every candidate drawn)."""
        for r in self.rejections:
            if r.id == candidate_id:
                return r
        raise KeyError(f"candidate {candidate_id} was not rejected or not traced")

    @cached_property
    def samples(self) -> list[Sample]:
        """The accepted samples as objects (built on first access, at the I/O edge)."""
        nan = np.full(self.parameters.shape[0], np.nan)
        mean = nan if self.success_mean is None else self.success_mean
        std = nan if self.success_std is None else self.success_std
        return [Sample(i, dict(zip(self.parameter_names, row)), self.mode, m, s)
                for i, (row, m, s) in enumerate(zip(self.parameters.tolist(), mean.tolist(), std.tolist()))]


def candidate_centres(model: ModelView, mode: int, constraint: np.ndarray | None, tau: float, k: int | None) -> np.ndarray:
    """Indices of the training points Algorithm 2 may pick as x_hat: F > tau, preferably of the
    context's mode (points across a mode boundary follow the other mode's rules), and the k
    nearest to c in constraint space for a constrained action."""
    sm = model.success_model
    good = sm.train_mean > tau
    if not good.any():
        raise SamplingError(f"no training point has predicted success above tau={tau:g} (highest is {sm.train_mean.max():.3f}); lower tau")
    same_mode = good & (model.train_modes == mode)
    eligible = np.flatnonzero(same_mode if same_mode.any() else good)
    dims = list(model.spec.constraint_dims)
    if constraint is None or not dims:
        return eligible
    k = k or max(3, int(round(0.1 * sm.X.shape[0])))  # the authors used 10% of the training set
    d = np.linalg.norm(sm.X[eligible][:, dims] - constraint[None, :], axis=1)
    k = min(k, eligible.size)
    nearest = np.argsort(d, kind="stable")[:k]
    return eligible[nearest]


def proposal_spread(sm: "SuccessModel", centres: np.ndarray, width: np.ndarray, dims: list[int]) -> np.ndarray:
    """``guided``'s proposal standard deviation (len(centres), len(dims)) in the features' own units.

    sigma_j(x_hat) = l_j * clip(std_GP(x_hat) / sqrt(C), 1/4, 1): a quarter of F's length scale
    l_j where F is certain (F barely changes there), up to one length scale where it is not;
    capped at a quarter of the parameter's range (a flat dimension has a huge length scale).
    The paper's rule, std_GP(x_hat) itself, is a standard deviation of success probability."""
    rel = np.clip(sm.train_std[centres] / np.sqrt(sm.constant), SPREAD_MIN, SPREAD_MAX)
    return np.minimum(rel[:, None] * sm.length_scale[dims][None, :], width[None, :] / 4.0)


def check_tau(tau: Any) -> float:
    """tau, a success probability F must reach, as a float in [0, 1] (an InputError naming tau otherwise)."""
    if not is_number(tau) or not 0.0 <= float(tau) <= 1.0:
        raise InputError(f"must be a number within [0, 1], got {tau!r}", field="tau")
    return float(tau)


MAX_SEED = 2**63 - 1  # seeds are stored with samples (a 64-bit integer column)


def check_seed(seed: Any, *, optional: bool = True, upper: int = MAX_SEED) -> int | None:
    """A random seed: an integer in [0, ``upper``] (None, a fresh one, where ``optional``); an
    InputError naming seed otherwise (numpy's own error for a negative seed is a bare ValueError)."""
    if seed is None and optional:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) <= upper:
        raise InputError(f"must be an integer in [0, {upper}]{' or null' if optional else ''}, got {seed!r}", field="seed")
    return int(seed)


def _check_arguments(count: Any, tau: Any, method: Any) -> None:
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_COUNT:
        raise InputError(f"count must be an integer in [1, {MAX_COUNT}], got {count!r}", field="count")
    check_tau(tau)
    if method not in METHODS:
        raise InputError(f"method must be one of {', '.join(METHODS)}, got {method!r}", field="method")


class _Streams:
    """Independent random streams, each consumed in candidate order (batch-size invariant)."""

    def __init__(self, seed: int | None) -> None:
        pick, normal, uniform = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(3))
        self.pick, self.normal, self.uniform = pick, normal, uniform

    def centres(self, n: int, size: int) -> np.ndarray:
        # floor(u * n) from doubles: bounded integers buffer 32-bit halves per call, doubles do not
        return np.minimum((self.pick.random(size) * n).astype(np.intp), n - 1)


def sample_parameters(model: ModelView, context: Mapping[str, Any], *, count: int = 1, method: Method | None = None,
                      tau: float = 0.5, verify: bool | None = None, seed: int | None = 0, k: int | None = None,
                      batch_size: int | None = None, max_rounds: int = 50, trace: bool = False, predict: bool = True,
                      group_size: int | None = None, trace_drivers: bool = True, robust_step: float | None = None,
                      within_data: bool | None = None) -> SampleResult:
    """``count`` parameter samples for ``context`` by ``method`` (default ``guided``).

    ``r_plus``/``r_minus`` are the paper's Algorithm 2 with and without verification (``verify``
    is the older spelling: True means ``r_plus``, False ``r_minus``). ``guided`` returns, per
    sample, the verified candidate F rates best among ``group_size`` and guarantees F >= tau
    there; by default the group holds 16 candidates, fewer (down to 3) where F has so many
    training points that evaluating it dominates (GROUP_KERNEL_BUDGET kernel terms per sample).
    ``predict`` evaluates F (mean and std) at every returned sample. ``trace`` records the rejected
    candidates (up to MAX_TRACE), with F's mean, std and drivers where F rejected them;
    ``trace_drivers`` False skips the drivers of outranked candidates (which no reason names:
    the service's stored rows keep only F's mean and std), a third of the trace's cost. ``guided``
    only (an InputError naming them with another method): ``robust_step`` (length scales, default
    ROBUST_STEP; 0: F at the candidate alone) is how far the ranking looks
    for F's worst mean (:func:`reasoning.ranking.robust_score`), and ``within_data`` rejects candidates outside the
    range of F's training data (reasons "dx below F's training data"). Raises SamplingError after
    ``max_rounds`` batches without enough samples; its message and ``by_literal`` say which
    literals (or F) rejected most candidates.
    """
    if method is None:
        method = DEFAULT_METHOD if verify is None else ("r_plus" if verify else "r_minus")
    _check_arguments(count, tau, method)
    seed = check_seed(seed)
    if group_size is None:
        group_size = min(max(GROUP_KERNEL_BUDGET // max(model.success_model.X.shape[0], 1), 3), GROUP_SIZE)  # np.clip: 10 us on scalars
    if isinstance(group_size, bool) or not isinstance(group_size, int) or not 1 <= group_size <= 1024:
        raise InputError(f"group_size must be an integer in [1, 1024], got {group_size!r}", field="group_size")
    for name, given in (("robust_step", robust_step), ("within_data", within_data)):
        if given is not None and method != "guided":
            raise InputError(f"applies to method guided only, not {method}", field=name)
    robust_step = ROBUST_STEP if robust_step is None else robust_step
    within_data = True if within_data is None else within_data
    if not is_number(robust_step) or not 0.0 <= float(robust_step) <= 10.0:
        raise InputError(f"must be a number of length scales within [0, 10] (each step at most a quarter of the parameter's range), "
                         f"got {robust_step!r}", field="robust_step")
    if not isinstance(within_data, (bool, np.bool_)):
        raise InputError(f"must be true or false, got {within_data!r}", field="within_data")
    tau = float(tau)
    verifying = method != "r_minus"
    spec = model.spec
    ctx = parse_context(spec, context)
    p = len(spec.parameters)
    env0 = environment(spec, ctx, np.zeros((1, p)))
    mode = int(ground_mode(spec, env0)[0])
    mode_name = model.require_learned(mode) if verifying else spec.modes[mode]
    cdims, pdims = list(spec.constraint_dims), list(spec.parameter_dims)
    c = features(spec, env0)[0, cdims] if cdims else None
    centres = candidate_centres(model, mode, c, tau, k)
    sm = model.success_model
    X_hat = sm.X[centres]
    low = np.asarray([q.low for q in spec.parameters])
    high = np.asarray([q.high for q in spec.parameters])
    data_low = data_high = None
    steps = np.zeros(0)
    if method == "guided":
        spread = np.zeros_like(X_hat)
        spread[:, pdims] = proposal_spread(sm, centres, high - low, pdims)
        n_uniform = group_size // 2 if cdims else 0  # search the free parameters directly given c
        group = group_size
        steps = robust_steps(sm, high - low, pdims, float(robust_step))
        if within_data and (rng := data_range(sm, pdims, high - low)) is not None:
            data_low, data_high = rng
    else:
        spread = np.repeat(sm.train_std[centres, None], X_hat.shape[1], axis=1)  # sampleGP(F, x_hat) as published
        n_uniform, group = 0, 1
    streams = _Streams(seed)
    # the first batch shrinks where F is large (a sparse F's 500 inducing points: about 16k kernel
    # terms, a few groups; most groups yield a sample) and later batches
    # double: the result does not depend on batch sizes, and one sample stays cheap at every size
    floor = 256 if sm.X.shape[0] <= 256 else max(4 * group, 16_384 // sm.X.shape[0])
    per_round = max(1, (batch_size or int(min(16_384, max(floor, 2 * count * group)))) // group)  # groups per batch
    grow = batch_size is None and floor < 256
    checker = model.checker() if verifying else None
    w = X_hat.shape[1]

    accepted_rows: list[np.ndarray] = []
    n_accepted = examined = 0
    by_literal: Counter[str] = Counter()
    rejections: list[Rejection] = []
    for _ in range(max_rounds):
        n = per_round * group
        n_local = per_round * (group - n_uniform)
        pick = streams.centres(centres.size, n_local)
        local = X_hat[pick] + streams.normal.standard_normal((n_local, w)) * spread[pick]
        x = local.reshape(per_round, group - n_uniform, w)
        if n_uniform:
            uni = np.empty((per_round, n_uniform, w))
            uni[..., pdims] = low + streams.uniform.random((per_round, n_uniform, p)) * (high - low)
            x = np.concatenate([x, uni], axis=1)
        x = x.reshape(n, w)
        if cdims:
            x[:, cdims] = c
        params = x[:, pdims]
        out_low, out_high = params < low, params > high
        ok = ~(out_low | out_high).any(axis=1)
        beyond_low = beyond_high = None
        if data_low is not None:  # within the bounds but outside F's experience
            beyond_low, beyond_high = (params < data_low) & ~out_low, (params > data_high) & ~out_high
            ok &= ~(beyond_low | beyond_high).any(axis=1)
        verdict = None
        if verifying:
            env = environment(spec, ctx, params)
            verdict = checker.check(ground(spec, env), np.full(n, mode, dtype=spec.code_dtype))  # type: ignore[union-attr]
            ok &= verdict.accepted
        f_low = np.zeros(n, dtype=bool)
        outranked = np.zeros(n, dtype=bool)
        if method == "guided":
            chosen, f_low, outranked = best_of_groups(sm, x, ok, tau, per_round, group, steps)
            ok = chosen
        # examine candidates in draw order (groups for guided) only up to the count-th accepted one
        pos = np.flatnonzero(ok)
        need = count - n_accepted
        stop = n if pos.size < need else (int(pos[need - 1]) // group + 1) * group
        take = pos[:need]
        accepted_rows.append(x[take])
        n_accepted += take.size
        rej = np.flatnonzero(~ok[:stop])
        _count_reasons(by_literal, rej, out_low, out_high, verdict, f_low, outranked, spec.parameter_names, beyond_low, beyond_high)
        if trace and len(rejections) < MAX_TRACE:
            rejections += _trace(sm, examined, rej[: MAX_TRACE - len(rejections)], x, params, out_low, out_high, verdict,
                                 f_low, outranked, tau, spec.parameter_names, pdims, trace_drivers, beyond_low, beyond_high)
        examined += stop
        if n_accepted >= count:
            break
        if grow:
            per_round = min(2 * per_round, max(1, 16_384 // group))
    if n_accepted < count:
        top = ", ".join(f"{lit} ({n})" for lit, n in by_literal.most_common(5))
        raise SamplingError(
            f"{method}: only {n_accepted} of {count} samples accepted after {examined} candidates in {max_rounds} rounds "
            f"(mode {mode_name}); most rejections by: {top}", by_literal=dict(by_literal), candidates=examined)
    X = np.concatenate(accepted_rows)[:count]
    mean, std = sm.predict(X) if predict else (None, None)
    guided = method == "guided"
    return SampleResult(spec.parameter_names, X[:, pdims], mean, std, mode_name, examined, examined - count, dict(by_literal),
                        rejections, verifying, method, tau, float(robust_step) if guided else None, bool(within_data) if guided else None)


BOUND_WORDS = ("its lower bound", "its upper bound")  # "dx below its lower bound"
DATA_WORDS = (BEYOND_DATA, BEYOND_DATA)  # "dx below F's training data"


def _side_reasons(names: tuple[str, ...], low: np.ndarray, high: np.ndarray, below: str, above: str) -> list[str]:
    """One candidate's reasons for parameters beyond a range, low sides first: "dx below ..."."""
    return [f"{n} below {below}" for n, b in zip(names, low) if b] + [f"{n} above {above}" for n, b in zip(names, high) if b]


def _count_sides(counter: Counter[str], names: tuple[str, ...], low: np.ndarray, high: np.ndarray, below: str, above: str) -> None:
    """Add the rows' (m, p) masks beyond a range to ``counter``, per parameter and side (as :func:`_side_reasons` words them)."""
    for n, lo_count, hi_count in zip(names, low.sum(axis=0).tolist(), high.sum(axis=0).tolist()):
        if lo_count:
            counter[f"{n} below {below}"] += lo_count
        if hi_count:
            counter[f"{n} above {above}"] += hi_count


def _count_reasons(counter: Counter[str], rej: np.ndarray, out_low: np.ndarray, out_high: np.ndarray, verdict: Any,
                   f_low: np.ndarray, outranked: np.ndarray, names: tuple[str, ...], beyond_low: np.ndarray | None = None,
                   beyond_high: np.ndarray | None = None) -> None:
    """Add per-literal rejection counts for the rejected rows ``rej`` (vectorised per distinct state)."""
    if rej.size == 0:
        return
    low, high = out_low[rej], out_high[rej]
    in_bounds = ~(low | high).any(axis=1)
    _count_sides(counter, names, low, high, *BOUND_WORDS)
    if beyond_low is not None and beyond_high is not None:  # the data range only where the bounds hold
        _count_sides(counter, names, beyond_low[rej] & in_bounds[:, None], beyond_high[rej] & in_bounds[:, None], *DATA_WORDS)
    if (cnt := int(f_low[rej].sum())):
        counter[F_BELOW_TAU] += cnt
    if (cnt := int(outranked[rej].sum())):
        counter[OUTRANKED] += cnt
    if verdict is not None:
        by_r = rej[in_bounds]
        by_r = by_r[~verdict.accepted[by_r]]
        per_state = np.bincount(verdict.index[by_r], minlength=len(verdict.verdicts))
        for v, cnt in zip(verdict.verdicts, per_state.tolist()):
            if cnt:
                for reason in v.reasons:
                    counter[reason] += cnt


def f_drivers(sm: "SuccessModel", x: np.ndarray, pdims: list[int], names: tuple[str, ...]) -> list[tuple[tuple[str, float], ...]]:
    """Per row of x (m, w): the parameters by how much F's mean changes per length scale, largest
    first, with the signed gradient (positive: increasing the parameter raises F)."""
    grad = sm.mean_gradient(x)[:, pdims] * sm.length_scale[pdims][None, :]
    order = np.argsort(-np.abs(grad), axis=1, kind="stable")
    return [tuple((names[j], float(g[j])) for j in o.tolist() if abs(g[j]) > 1e-6) for g, o in zip(grad, order)]


def f_rejection_reason(mean: float, std: float, tau: float, drivers: tuple[tuple[str, float], ...]) -> str:
    """One line for a candidate F doubts: its mean and std, tau, and what would raise F."""
    move = ", ".join(f"{'increase' if g > 0 else 'decrease'} {name}" for name, g in drivers[:2])
    return f"{F_BELOW_TAU}: F = {mean:.2f} ± {std:.2f} < {tau:g}" + (f" (F rises if you {move})" if move else "")


def _trace(sm: "SuccessModel", offset: int, rej: np.ndarray, x: np.ndarray, params: np.ndarray, out_low: np.ndarray,
           out_high: np.ndarray, verdict: Any, f_low: np.ndarray, outranked: np.ndarray, tau: float,
           names: tuple[str, ...], pdims: list[int], all_drivers: bool = True, beyond_low: np.ndarray | None = None,
           beyond_high: np.ndarray | None = None) -> list[Rejection]:
    """Rejection records for the traced rows; F's mean, std and drivers batched over F's rejections
    (drivers of outranked candidates only with ``all_drivers``)."""
    fi = rej[f_low[rej] | outranked[rej]]
    f_info: dict[int, tuple[float, float, tuple[tuple[str, float], ...]]] = {}
    if fi.size:
        mean, std = sm.predict(x[fi])
        wanted = np.ones(fi.size, dtype=bool) if all_drivers else f_low[fi]
        moves: list[tuple[tuple[str, float], ...]] = [()] * fi.size
        if wanted.any():
            for j, d in zip(np.flatnonzero(wanted).tolist(), f_drivers(sm, x[fi[wanted]], pdims, names)):
                moves[j] = d
        for i, m_, s_, d in zip(fi.tolist(), mean.tolist(), std.tolist(), moves):
            f_info[i] = (m_, s_, d)
    out = []
    bounded = (out_low[rej] | out_high[rej]).any(axis=1).tolist()
    for i, rows, off in zip(rej.tolist(), params[rej].tolist(), bounded):
        reasons: list[str] = []
        if off:
            reasons = _side_reasons(names, out_low[i], out_high[i], *BOUND_WORDS)
        elif beyond_low is not None and beyond_high is not None:
            reasons = _side_reasons(names, beyond_low[i], beyond_high[i], *DATA_WORDS)
        violated: tuple[Violation, ...] = ()
        m = s = None
        drivers: tuple[tuple[str, float], ...] = ()
        if not off and verdict is not None and not verdict.accepted[i]:  # R's literals too where F's data range rejected it
            v = verdict.verdict(i)
            reasons += list(v.reasons)
            violated = v.violated
        elif i in f_info:
            m, s, drivers = f_info[i]
            reasons.append(f_rejection_reason(m, s, tau, drivers) if f_low[i] else f"{OUTRANKED} (F = {m:.2f} ± {s:.2f})")
        out.append(Rejection(offset + i, dict(zip(names, rows)), tuple(reasons), violated, m, s, drivers))
    return out
