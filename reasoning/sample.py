"""Algorithm 2 of the paper: sampling execution parameters from F, verified against R by clingo.

Free action: pick a training point x_hat whose predicted success exceeds tau, draw
x ~ N(x_hat, std_GP(x_hat)), accept iff the preconditions of the context's mode hold.
Constrained action: x_hat is restricted to the k nearest training points to the constraint c and
the constrained dimensions of x are fixed to c. Candidates are drawn and verified in batches;
the result is the same as the one-at-a-time loop drawing from the same random stream would give
(the first ``count`` accepted candidates in draw order), with exact rejection statistics.
"""
from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from rules.errors import InputError, SamplingError
from rules.experiences import parse_context
from rules.relations import environment, features, ground, ground_mode
from rules.vocabulary import Violation

from .grounding import ModelView

__all__ = ["Sample", "Rejection", "SampleResult", "sample_parameters", "candidate_centres"]

MAX_COUNT = 100_000
MAX_TRACE = 10_000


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
    """A rejected candidate: its id in draw order, parameters and the literals that rejected it."""

    id: int
    parameters: dict[str, float]
    reasons: tuple[str, ...]
    violated: tuple[Violation, ...] = ()

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "parameters": self.parameters, "reasons": list(self.reasons), "violated": [v.to_json() for v in self.violated]}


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


def sample_parameters(model: ModelView, context: Mapping[str, Any], *, count: int = 1, tau: float = 0.5,
                      verify: bool = True, seed: int | None = 0, k: int | None = None, batch_size: int | None = None,
                      max_rounds: int = 50, trace: bool = False, predict: bool = True) -> SampleResult:
    """Algorithm 2 (R+ with ``verify``, the paper's R- without): ``count`` samples for ``context``.

    ``predict`` evaluates F (mean and std) at every accepted sample, one batched GP prediction.
    Raises SamplingError after ``max_rounds`` batches without enough accepted candidates; its
    message and ``by_literal`` say which literals rejected most candidates.
    """
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_COUNT:
        raise InputError(f"count must be an integer in [1, {MAX_COUNT}], got {count!r}", field="count")
    if isinstance(tau, bool) or not isinstance(tau, (int, float)) or not np.isfinite(tau):
        raise InputError(f"tau must be a finite number, got {tau!r}", field="tau")
    spec = model.spec
    ctx = parse_context(spec, context)
    p = len(spec.parameters)
    env0 = environment(spec, ctx, np.zeros((1, p)))
    mode = int(ground_mode(spec, env0)[0])
    mode_name = model.require_learned(mode) if verify else spec.modes[mode]
    cdims = list(spec.constraint_dims)
    pdims = list(spec.parameter_dims)
    c = features(spec, env0)[0, cdims] if cdims else None
    centres = candidate_centres(model, mode, c, float(tau), k)
    sm = model.success_model
    X_hat, std_hat = sm.X[centres], sm.train_std[centres]
    low = np.asarray([q.low for q in spec.parameters])
    high = np.asarray([q.high for q in spec.parameters])
    # x_hat picks and proposal noise from two streams of the seed: either stream cut into any batch
    # sizes gives the same draws, so the batch size never changes the samples
    rng_pick, rng_noise = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    batch = batch_size or int(min(16_384, max(256, 2 * count)))
    checker = model.checker() if verify else None

    accepted_rows: list[np.ndarray] = []
    n_accepted = 0
    examined = 0
    by_literal: Counter[str] = Counter()
    rejections: list[Rejection] = []
    for _ in range(max_rounds):
        pick = rng_pick.integers(0, centres.size, size=batch)
        x = X_hat[pick] + rng_noise.standard_normal((batch, X_hat.shape[1])) * std_hat[pick, None]  # sampleGP(F, x_hat)
        if cdims:
            x[:, cdims] = c
        params = x[:, pdims]
        out_low, out_high = params < low, params > high
        ok = ~(out_low | out_high).any(axis=1)
        verdict = None
        if verify:
            env = environment(spec, ctx, params)
            states = ground(spec, env)
            verdict = checker.check(states, np.full(batch, mode, dtype=np.int8))  # type: ignore[union-attr]
            ok &= verdict.accepted
        # examine candidates in draw order only up to the count-th accepted one
        pos = np.flatnonzero(ok)
        need = count - n_accepted
        stop = batch if pos.size < need else int(pos[need - 1]) + 1
        take = pos[:need]
        accepted_rows.append(x[take])
        n_accepted += take.size
        rej = np.flatnonzero(~ok[:stop])
        _count_reasons(by_literal, rej, out_low, out_high, verdict, spec.parameter_names)
        if trace and len(rejections) < MAX_TRACE:
            for i in rej[: MAX_TRACE - len(rejections)].tolist():
                v = verdict.verdict(i) if verdict is not None else None
                rejections.append(_rejection(examined + i, params[i], out_low[i], out_high[i], v, spec.parameter_names))
        examined += stop
        if n_accepted >= count:
            break
    if n_accepted < count:
        top = ", ".join(f"{lit} ({n})" for lit, n in by_literal.most_common(5))
        raise SamplingError(
            f"only {n_accepted} of {count} samples accepted after {examined} candidates in {max_rounds} rounds "
            f"(mode {mode_name}); most rejections by: {top}", by_literal=dict(by_literal), candidates=examined)
    X = np.concatenate(accepted_rows)[:count]
    mean, std = sm.predict(X) if predict else (None, None)
    return SampleResult(spec.parameter_names, X[:, pdims], mean, std, mode_name, examined, examined - count, dict(by_literal), rejections, verify)


def _count_reasons(counter: Counter[str], rej: np.ndarray, out_low: np.ndarray, out_high: np.ndarray, verdict: Any,
                   names: tuple[str, ...]) -> None:
    """Add per-literal rejection counts for the rejected rows ``rej`` (vectorised per distinct state)."""
    if rej.size == 0:
        return
    low, high = out_low[rej], out_high[rej]
    for j, n in enumerate(names):
        if (cnt := int(low[:, j].sum())):
            counter[f"{n} below its lower bound"] += cnt
        if (cnt := int(high[:, j].sum())):
            counter[f"{n} above its upper bound"] += cnt
    if verdict is not None:
        in_bounds = rej[~(low | high).any(axis=1)]
        per_state = np.bincount(verdict.index[in_bounds], minlength=len(verdict.verdicts))
        for v, cnt in zip(verdict.verdicts, per_state.tolist()):
            if cnt:
                for reason in v.reasons:
                    counter[reason] += cnt


def _rejection(i: int, params: np.ndarray, low: np.ndarray, high: np.ndarray, v: Any, names: tuple[str, ...]) -> Rejection:
    reasons = [f"{n} below its lower bound" for n, b in zip(names, low) if b]
    reasons += [f"{n} above its upper bound" for n, b in zip(names, high) if b]
    violated: tuple[Violation, ...] = ()
    if v is not None and not reasons:
        reasons += list(v.reasons)
        violated = v.violated
    return Rejection(i, {n: float(x) for n, x in zip(names, params)}, tuple(reasons), violated)
