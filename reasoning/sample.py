"""Sampling execution parameters by a strategy (:mod:`execplain.reasoning.samplers`): the paper's Algorithm 2
(:class:`Algorithm2`: ``r_plus``, ``r_minus``) and :class:`Guided` (the default).

Algorithm 2 (free action): pick a training point x_hat whose predicted success exceeds tau, draw
x ~ N(x_hat, std_GP(x_hat)), accept iff the preconditions of the context's mode hold (``r_plus``)
or without checking (``r_minus``). Constrained action: x_hat is restricted to the k nearest
training points to the constraint c and the constrained dimensions of x are fixed to c.

``guided`` (the default) asks F at the candidate itself: each sample is the best of a group of
candidates that clingo verifies and whose F reaches tau. "Best" is robust (:mod:`execplain.reasoning.ranking`):
F's worst mean at the candidate and half a length scale away along each free parameter, less
F's std, so that a grasp at the edge of the success region (where a small execution error fails)
loses to one inside it; and only candidates within the range the robot tried compete, per
parameter however narrow (beyond it F's mean is extrapolation, not experience). ``robust_step=0`` and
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
from typing import TYPE_CHECKING, Any

import numpy as np

from execplain.rules.errors import InputError, SamplingError
from execplain.rules.experiences import parse_context
from execplain.rules.relations import environment, features, ground_mode, quantities

from .candidates import Candidates, Rejection, count_reasons, f_drivers, trace_rejections
from .features import features_at, jacobian_at, parameter_drivers
from .grounding import ModelView
from .plan import SPREAD_MAX, SPREAD_MIN
from .ranking import ROBUST_STEP
from .samplers import (
    BEYOND_DATA,
    DEFAULT_METHOD,
    F_BELOW_TAU,
    METHODS,
    OUTRANKED,
    Algorithm2,
    Guided,
    Method,
    Sampler,
    check_tau,
    f_rejection_reason,
    sampler_for,
)
from .severity import SEVERE_RISK, severe_risk

if TYPE_CHECKING:
    from .sparse import AnySuccessModel as SuccessModel

__all__ = [
    "Sample",
    "Rejection",
    "SampleResult",
    "sample_parameters",
    "check_tau",
    "check_seed",
    "MAX_SEED",
    "MAX_COUNT",
    "MAX_TRACE",
    "candidate_centres",
    "proposal_spread",
    "METHODS",
    "DEFAULT_METHOD",
    "Method",
    "F_BELOW_TAU",
    "OUTRANKED",
    "BEYOND_DATA",
    "SEVERE_RISK",
    "NONFINITE",
    "ROBUST_STEP",
    "f_drivers",
    "f_rejection_reason",
    "Guided",
    "Algorithm2",
    "Sampler",
    "sampler_for",
]

MAX_COUNT = 100_000
MAX_TRACE = 10_000
FIRST_BATCH = 16  # candidates in the first batch at least (one group of guided's 16) ...
MAX_BATCH = 16_384  # ... and at most in any batch
MAX_SEED = 2**63 - 1  # seeds are stored with samples (a 64-bit integer column)
NONFINITE = "a relation's quantity is not a finite number"  # by_literal: candidates refused for it
RISK_SCREEN_MARGIN = 1e-4  # S's float32 screen decides the risk bound farther than this from it (its error is ~1e-5)


@dataclass(frozen=True)
class Sample:
    """An accepted parameterisation with its mode, F's predicted success and S's predicted severe
    risk (None where the model has no severity model S)."""

    id: int
    parameters: dict[str, float]
    mode: str
    success_mean: float
    success_std: float
    severe_risk: float | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "parameters": self.parameters,
            "mode": self.mode,
            "success_mean": self.success_mean,
            "success_std": self.success_std,
            "severe_risk": self.severe_risk,
        }


@dataclass(frozen=True)
class SampleResult:
    """Accepted parameters (count, p) with F's mean and std (None when not predicted), the
    sampler that drew them, and the rejection summary (reason -> count) over all candidates
    examined and, on request, the traced rejections."""

    sampler: Sampler
    parameter_names: tuple[str, ...]
    parameters: np.ndarray
    success_mean: np.ndarray | None
    success_std: np.ndarray | None
    mode: str
    candidates: int
    by_literal: dict[str, int]
    rejections: list[Rejection] = field(default_factory=list)
    severe_risk: np.ndarray | None = None  # S's risk at each sample (None: the model has no S)

    @property
    def rejected(self) -> int:
        return self.candidates - int(self.parameters.shape[0])

    @property
    def verified(self) -> bool:
        return self.sampler.verifying

    @property
    def method(self) -> Method:
        return self.sampler.method

    @property
    def tau(self) -> float:
        return self.sampler.tau

    @property
    def robust_step(self) -> float | None:
        """guided's ranking step (None for Algorithm 2)."""
        return self.sampler.robust_step if isinstance(self.sampler, Guided) else None

    @property
    def within_data(self) -> bool | None:
        return self.sampler.within_data if isinstance(self.sampler, Guided) else None

    def summary(self) -> dict[str, Any]:
        """The sampler's JSON summary with the candidate counts."""
        return {
            **self.sampler.to_json(),
            "verified": self.verified,
            "mode": self.mode,
            "candidates": self.candidates,
            "rejected": self.rejected,
            "by_literal": self.by_literal,
        }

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
        risk: list[float | None] = [None] * self.parameters.shape[0] if self.severe_risk is None else self.severe_risk.tolist()
        return [
            Sample(i, dict(zip(self.parameter_names, row)), self.mode, m, s, r)
            for i, (row, m, s, r) in enumerate(zip(self.parameters.tolist(), mean.tolist(), std.tolist(), risk))
        ]


def candidate_centres(model: ModelView, mode: int, constraint: np.ndarray | None, tau: float, k: int | None) -> np.ndarray:
    """Indices of the training points Algorithm 2 may pick as x_hat (:meth:`execplain.reasoning.plan.SamplingPlan.centres`)."""
    return model.plan.centres(mode, constraint, tau, k)


def proposal_spread(sm: "SuccessModel", centres: np.ndarray, width: np.ndarray, dims: list[int]) -> np.ndarray:
    """``guided``'s proposal standard deviation (len(centres), len(dims)) in the features' own units.

    sigma_j(x_hat) = l_j * clip(std_GP(x_hat) / sqrt(C), 1/4, 1): a quarter of F's length scale
    l_j where F is certain (F barely changes there), up to one length scale where it is not;
    capped at a quarter of the parameter's range (a flat dimension has a huge length scale).
    The paper's rule, std_GP(x_hat) itself, is a standard deviation of success probability.
    (The plan computes it once per model for every training point.)"""

    rel = np.clip(sm.train_std[centres] / np.sqrt(sm.constant), SPREAD_MIN, SPREAD_MAX)
    return np.minimum(rel[:, None] * sm.length_scale[dims][None, :], width[None, :] / 4.0)


def data_lacks(plan: Any, mode: int, constraint: np.ndarray | None) -> str:
    """What F's data holds near a constrained context, in words: how many training successes of
    the mode lie within one of F's length scales (in constraint space) and how far the nearest
    is, in the constraint feature where it is farthest in length scales, against F's length
    scale there ("no success within F's length scale of this context: ...")."""
    if constraint is None or not plan.cdims:
        return ""
    sm, spec = plan.success_model, plan.spec
    y = getattr(sm, "y", None)  # the labels (an exact F), else F's mean at its inducing points
    won = (np.asarray(y if isinstance(y, np.ndarray) else plan.train_mean) > 0.5) & (plan.train_modes == mode)
    if not won.any():
        return f"F's data holds no success in mode {spec.modes[mode]}"
    ls = sm.length_scale[plan.cdims]
    gap = (plan.X[won][:, plan.cdims] - np.asarray(constraint)[None, :]) / ls[None, :]
    dist = np.linalg.norm(gap, axis=1)
    near, within = int(np.argmin(dist)), int(np.count_nonzero(dist <= 1.0))
    k = int(np.argmax(np.abs(gap[near])))
    f = spec.features[plan.cdims[k]]
    unit = f" {f.unit}" if f.unit else ""
    where = (
        f"the nearest success is {abs(float(gap[near, k] * ls[k])):.3g}{unit} away in {f.name}"
        + (f" ({f.source})" if f.source != f.name else "")
        + ", "
        f"F's length scale there is {float(ls[k]):.3g}{unit}"
    )
    if within == 0:
        return f"no success within F's length scale of this context: {where}"
    return f"only {within} success{'es' if within > 1 else ''} within F's length scale of this context: {where}"


def check_seed(seed: Any, *, optional: bool = True, upper: int = MAX_SEED) -> int | None:
    """A random seed: an integer in [0, ``upper``] (None, a fresh one, where ``optional``); an
    InputError naming seed otherwise (numpy's own error for a negative seed is a bare ValueError)."""
    if seed is None and optional:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) <= upper:
        raise InputError(f"must be an integer in [0, {upper}]{' or null' if optional else ''}, got {seed!r}", field="seed")
    return int(seed)


def _check_count(count: Any) -> None:
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_COUNT:
        raise InputError(f"count must be an integer in [1, {MAX_COUNT}], got {count!r}", field="count")


class _Streams:
    """Independent random streams, each consumed in candidate order (batch-size invariant): the
    three children of SeedSequence(seed) (centre picks, normal draws, uniform draws), each built
    on first use (a free action never draws uniformly)."""

    def __init__(self, seed: int | None) -> None:
        # seed None: fresh entropy, shared by the children
        self._entropy = np.random.SeedSequence().entropy if seed is None else seed
        self.pick, self.normal = self._child(0), self._child(1)
        self._uniform: np.random.Generator | None = None

    def _child(self, i: int) -> np.random.Generator:
        # SeedSequence(seed).spawn(3)[i] without building the root or the other children
        return np.random.Generator(np.random.PCG64(np.random.SeedSequence(self._entropy, spawn_key=(i,))))

    @property
    def uniform(self) -> np.random.Generator:
        if self._uniform is None:
            self._uniform = self._child(2)
        return self._uniform

    def centres(self, n: int, size: int) -> np.ndarray:
        # floor(u * n) from doubles: bounded integers buffer 32-bit halves per call, doubles do not
        return np.minimum((self.pick.random(size) * n).astype(np.intp), n - 1)


def sample_parameters(
    model: ModelView,
    context: Mapping[str, Any],
    sampler: Sampler | None = None,
    *,
    count: int = 1,
    seed: int | None = 0,
    trace: bool = False,
    batch_size: int | None = None,
    max_rounds: int = 50,
    predict: bool = True,
) -> SampleResult:
    """``count`` parameter samples for ``context`` by ``sampler`` (default :class:`Guided`).

    Candidates are drawn from the sampler's proposal in batches and verified with one clingo
    call per batch (unless the sampler does not verify); the sampler selects the samples among
    them. ``trace`` records the rejected candidates (up to MAX_TRACE), with F's mean, std and
    drivers where F rejected them; ``predict`` evaluates F (mean and std) at every returned
    sample. ``batch_size`` (candidates per batch) changes the cost, never the samples. Raises
    SamplingError after ``max_rounds`` batches without enough samples; its message and
    ``by_literal`` say which literals (or F) rejected most candidates.
    """
    if sampler is None:
        sampler = Guided()
    elif not isinstance(sampler, Sampler):
        raise InputError(
            f"must be a sampler (Guided, Algorithm2; reasoning.sampler_for maps a method name), got {sampler!r}", field="sampler"
        )
    _check_count(count)
    seed = check_seed(seed)
    plan = model.plan
    spec = model.spec
    ctx = parse_context(spec, context)
    p = plan.p
    cdims, pdims = plan.cdims, plan.pdims
    if plan.context_free:
        mode, c = 0, None
    else:
        env0 = environment(spec, ctx, np.zeros((1, p)))
        mode = int(ground_mode(spec, env0)[0])
        c = features(spec, env0)[0, cdims] if cdims else None
    verifying = sampler.verifying
    mode_name = model.require_learned(mode) if verifying else spec.modes[mode]
    mixed = plan.mixed
    proposal = plan.parameter_proposal(sampler, mode, c, ctx) if mixed else plan.proposal(sampler, mode, c)
    X_hat, spread, group, n_uniform = proposal.centres, proposal.spread, proposal.group, proposal.uniform
    low, high = plan.low, plan.high
    rng = sampler.data_range(plan)
    data_low, data_high = rng if rng is not None else (None, None)
    ulow, uhigh = low, high  # the uniform search given c: within the bounds, and the range the robot tried where kept to
    if rng is not None and not mixed:
        ulow, uhigh = np.maximum(low, rng[0]), np.minimum(high, rng[1])
    sm = plan.success_model
    severity = plan.severity_model
    bound = sampler.max_severe_risk if severity is not None else None  # S bounds the risk where the model has one
    streams = _Streams(seed)
    # The steady batch holds twice the candidates ``count`` needs, at least 256 (fewer where F is
    # large: a sparse F's 500 inducing points make 16k kernel terms a few groups, and batches then
    # double up to MAX_BATCH); the first batch is a quarter more than ``count`` needs (at least
    # FIRST_BATCH) and batches double up to the steady one. The result does not depend on batch
    # sizes; one sample costs one small batch, and an impossible context still fails after about
    # ``max_rounds`` steady batches.
    floor = 256 if plan.n_train <= 256 else max(4 * group, MAX_BATCH // plan.n_train)
    steady = min(MAX_BATCH, max(floor, 2 * count * group))
    first = min(steady, max(FIRST_BATCH, 5 * count * group // 4))
    per_round = max(1, (batch_size or first) // group)  # groups per batch
    most = max(1, (batch_size or (MAX_BATCH if floor < 256 else steady)) // group)
    grow = batch_size is None
    checker = model.checker() if verifying else None
    grounding = plan.grounding(ctx) if verifying else None
    w = X_hat.shape[1]  # the draws' width: F's features, or the parameters (mixed features)
    fdims = plan.fdims if mixed else pdims  # where the data range applies
    data_names = plan.data_names if mixed else None
    drivers_of = (lambda xs, ps: parameter_drivers(sm, xs, jacobian_at(spec, ctx, ps), spec.parameter_names)) if mixed else None

    accepted_rows: list[np.ndarray] = []
    accepted_params: list[np.ndarray] = []
    n_accepted = examined = 0
    by_literal: Counter[str] = Counter()
    rejections: list[Rejection] = []
    for _ in range(max_rounds):
        n = per_round * group
        n_local = per_round * (group - n_uniform)
        pick = streams.centres(X_hat.shape[0], n_local)
        local = X_hat[pick] + streams.normal.standard_normal((n_local, w)) * spread[pick]
        x = local.reshape(per_round, group - n_uniform, w)
        if n_uniform:
            uni = np.empty((per_round, n_uniform, w))
            uni[..., slice(None) if mixed else pdims] = ulow + streams.uniform.random((per_round, n_uniform, p)) * (uhigh - ulow)
            x = np.concatenate([x, uni], axis=1)
        x = x.reshape(n, w)
        if mixed:  # parameters drawn: F's input is g(c, P)
            params = x
            with np.errstate(all="ignore"):
                x = features_at(spec, ctx, params)
        else:
            if cdims:
                x[:, cdims] = c
            params = x[:, plan.pcols]
        out_low, out_high = params < low, params > high
        ok = ~(out_low | out_high).any(axis=1)
        if mixed:
            ok &= np.isfinite(x).all(axis=1)
        beyond_low = beyond_high = None
        if data_low is not None:  # within the bounds but outside F's experience
            if mixed:  # F's parameter-driven features outside their training range, for rows within the bounds
                fx, inside = x[:, fdims], ~(out_low | out_high).any(axis=1)[:, None]
                beyond_low, beyond_high = (fx < data_low) & inside, (fx > data_high) & inside
            else:
                beyond_low, beyond_high = (params < data_low) & ~out_low, (params > data_high) & ~out_high
            ok &= ~(beyond_low | beyond_high).any(axis=1)
        verdict = None
        flagged = True  # whether some relation's quantity may be non-finite (unverified: not known)
        if checker is not None and grounding is not None:
            try:  # every non-finite value from finite inputs raises one of these: a clean grounding needs no check below
                with np.errstate(invalid="raise", divide="raise", over="raise", under="ignore"):
                    codes = grounding(params)
                flagged = False
            except FloatingPointError:
                with np.errstate(all="ignore"):  # a user's relation undefined here: no literal holds, and the sample is refused below
                    codes = grounding(params)
            verdict = checker.check(codes, np.full(n, mode, dtype=spec.code_dtype))
            ok &= verdict.accepted
        risky = risk = None
        if bound is not None and severity is not None:  # S asked where everything else accepts
            risk = np.zeros(n)
            idx = np.flatnonzero(ok)
            if idx.size:  # (ok rows are finite and within their bounds)
                r = np.clip(severity.screen_mean(x[idx]), 0.0, 1.0)  # float32, within 1e-4 of S's mean ...
                near = ~np.isfinite(r) | (np.abs(r - bound) <= RISK_SCREEN_MARGIN)
                if near.any():  # ... and S's exact mean where that could decide
                    r[near] = severe_risk(severity, x[idx[near]])
                risk[idx] = r
            risky = risk > bound
            ok &= ~risky
        chosen, f_low, outranked = sampler.select(plan, x, ok, per_round, group, proposal.steps, proposal.tau)
        nonfinite = None
        if flagged and chosen.any():  # a user's relation can be NaN or infinite where its expression is undefined: never a sample
            rows = np.flatnonzero(chosen)
            with np.errstate(all="ignore"):
                bad = ~np.isfinite(quantities(spec, environment(spec, ctx, params[rows]))).all(axis=1)
            if bad.any():
                chosen[rows[bad]] = False
                nonfinite = np.zeros(n, dtype=bool)
                nonfinite[rows[bad]] = True
        cands = Candidates(x, params, out_low, out_high, beyond_low, beyond_high, verdict, f_low, outranked, chosen, risky, risk, bound)
        # examine candidates in draw order (groups for guided) only up to the count-th accepted one
        pos = np.flatnonzero(chosen)
        need = count - n_accepted
        stop = n if pos.size < need else (int(pos[need - 1]) // group + 1) * group
        take = pos[:need]
        accepted_rows.append(x[take])
        accepted_params.append(params[take])
        n_accepted += take.size
        rej = np.flatnonzero(~chosen[:stop])
        count_reasons(by_literal, cands, rej, spec.parameter_names, data_names)
        if nonfinite is not None and (cnt := int(np.count_nonzero(nonfinite[rej]))):
            by_literal[NONFINITE] += cnt
        if trace and len(rejections) < MAX_TRACE:
            rejections += trace_rejections(
                sm, examined, cands, rej[: MAX_TRACE - len(rejections)], sampler.tau, spec.parameter_names, pdims, data_names, drivers_of
            )
        examined += stop
        if n_accepted >= count:
            break
        if grow:
            per_round = min(2 * per_round, most)
    if n_accepted < count:
        top = ", ".join(f"{lit} ({n})" for lit, n in by_literal.most_common(5))
        lacks = data_lacks(plan, mode, c)
        raise SamplingError(
            f"{sampler.method}: only {n_accepted} of {count} samples accepted after {examined} candidates in {max_rounds} rounds "
            f"(mode {mode_name}); most rejections by: {top}" + (f"; {lacks}" if lacks else ""),
            by_literal=dict(by_literal),
            candidates=examined,
        )
    X = np.concatenate(accepted_rows)[:count]
    mean, std = sm.predict(X) if predict else (None, None)
    risk_at = None if severity is None else severe_risk(severity, X)
    return SampleResult(
        sampler=sampler,
        parameter_names=spec.parameter_names,
        parameters=np.concatenate(accepted_params)[:count] if mixed else X[:, pdims],
        success_mean=mean,
        success_std=std,
        mode=mode_name,
        candidates=examined,
        by_literal=dict(by_literal),
        rejections=rejections,
        severe_risk=risk_at,
    )
