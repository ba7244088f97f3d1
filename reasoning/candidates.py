"""One batch of candidates with every verdict on them, and what is said about the rejected ones.

:class:`Candidates` carries the candidate rows and their masks together (outside the bounds,
outside F's data range, R's batch verdict, F below tau, outranked, chosen), so that counting
rejections per reason and tracing them read one object.
"""

from __future__ import annotations

import functools
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from execplain.rules.vocabulary import Violation

from .samplers import BEYOND_DATA, F_BELOW_TAU, OUTRANKED, f_rejection_reason
from .severity import SEVERE_RISK, risk_reason
from .verify import BatchVerdict

if TYPE_CHECKING:
    from .sparse import AnySuccessModel as SuccessModel

__all__ = ["Candidates", "Rejection", "count_reasons", "side_words", "trace_rejections", "f_drivers", "BOUND_WORDS", "DATA_WORDS"]

BOUND_WORDS = ("its lower bound", "its upper bound")  # "dx below its lower bound"
DATA_WORDS = (BEYOND_DATA, BEYOND_DATA)  # "dz above the range the robot tried"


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
        success = (
            None
            if self.success_mean is None
            else {  # rejected by F: its mean, std and what would raise it
                "mean": self.success_mean,
                "std": self.success_std,
                "drivers": [{"parameter": n, "gradient_per_length_scale": g} for n, g in self.f_drivers],
            }
        )
        return {
            "id": self.id,
            "parameters": self.parameters,
            "reasons": list(self.reasons),
            "violated": [v.to_json() for v in self.violated],
            "success": success,
        }


@dataclass(frozen=True)
class Candidates:
    """n candidates (features ``x`` (n, w), parameters ``params`` (n, p)) and their verdicts:
    per parameter below/above its bounds and (guided) F's data range, R's batch verdict (None
    unverified), F below tau and outranked (None where F does not select), and ``chosen``."""

    x: np.ndarray
    params: np.ndarray
    out_low: np.ndarray
    out_high: np.ndarray
    beyond_low: np.ndarray | None
    beyond_high: np.ndarray | None
    verdict: BatchVerdict | None
    f_low: np.ndarray | None
    outranked: np.ndarray | None
    chosen: np.ndarray
    risky: np.ndarray | None = None  # refused by the severe-risk bound (None: no bound applied)
    risk: np.ndarray | None = None  # S's risk where it was asked (0 elsewhere)
    bound: float | None = None


def _side_reasons(names: tuple[str, ...], low: np.ndarray, high: np.ndarray, below: str, above: str) -> list[str]:
    """One candidate's reasons for parameters beyond a range, low sides first: "dx below ..."."""
    return [f"{n} below {below}" for n, b in zip(names, low) if b] + [f"{n} above {above}" for n, b in zip(names, high) if b]


@functools.lru_cache(maxsize=64)
def side_words(names: tuple[str, ...], data_names: tuple[str, ...] | None = None) -> tuple[str, ...]:
    """The reasons per column of [below bounds, above bounds, below data, above data] masks (4p,);
    ``data_names`` name the data range's columns where they are not the parameters (mixed features)."""
    (lo, hi), (dlo, dhi) = BOUND_WORDS, DATA_WORDS
    data = names if data_names is None else data_names
    return tuple(
        [f"{n} below {lo}" for n in names]
        + [f"{n} above {hi}" for n in names]
        + [f"{n} below {dlo}" for n in data]
        + [f"{n} above {dhi}" for n in data]
    )


def count_reasons(
    counter: Counter[str], c: Candidates, rej: np.ndarray, names: tuple[str, ...], data_names: tuple[str, ...] | None = None
) -> None:
    """Add per-reason rejection counts for the rejected rows ``rej`` (vectorised per distinct state)."""
    if rej.size == 0:
        return
    words = side_words(names, data_names)
    low, high = c.out_low[rej], c.out_high[rej]
    in_bounds = ~(low | high).any(axis=1)
    sides = [low, high]
    if c.beyond_low is not None and c.beyond_high is not None:  # the data range only where the bounds hold
        sides += [c.beyond_low[rej] & in_bounds[:, None], c.beyond_high[rej] & in_bounds[:, None]]
    for word, cnt in zip(words, np.count_nonzero(np.concatenate(sides, axis=1), axis=0).tolist()):
        if cnt:
            counter[word] += cnt
    if c.risky is not None and (cnt := int(np.count_nonzero(c.risky[rej]))):
        counter[SEVERE_RISK] += cnt
    if c.f_low is not None and (cnt := int(np.count_nonzero(c.f_low[rej]))):
        counter[F_BELOW_TAU] += cnt
    if c.outranked is not None and (cnt := int(np.count_nonzero(c.outranked[rej]))):
        counter[OUTRANKED] += cnt
    verdict = c.verdict
    if verdict is not None:
        by_r = rej[in_bounds]
        by_r = by_r[~verdict.accepted[by_r]]
        if by_r.size == 0:
            return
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


def trace_rejections(
    sm: "SuccessModel",
    offset: int,
    c: Candidates,
    rej: np.ndarray,
    tau: float,
    names: tuple[str, ...],
    pdims: list[int],
    data_names: tuple[str, ...] | None = None,
    drivers_of: Callable[[np.ndarray, np.ndarray], list[tuple[tuple[str, float], ...]]] | None = None,
) -> list[Rejection]:
    """Rejection records for the traced rows ``rej`` (ids ``offset`` + row); F's mean, std and
    drivers batched over F's rejections. ``drivers_of(x, params)`` gives the drivers where F's
    features are not the parameters themselves (mixed features: the chain rule)."""
    n = c.x.shape[0]
    f_low = np.zeros(n, dtype=bool) if c.f_low is None else c.f_low
    outranked = np.zeros(n, dtype=bool) if c.outranked is None else c.outranked
    fi = rej[f_low[rej] | outranked[rej]]
    f_info: dict[int, tuple[float, float, tuple[tuple[str, float], ...]]] = {}
    if fi.size:
        mean, std = sm.predict(c.x[fi])
        drivers_f = f_drivers(sm, c.x[fi], pdims, names) if drivers_of is None else drivers_of(c.x[fi], c.params[fi])
        for i, m_, s_, d in zip(fi.tolist(), mean.tolist(), std.tolist(), drivers_f):
            f_info[i] = (m_, s_, d)
    out = []
    bounded = (c.out_low[rej] | c.out_high[rej]).any(axis=1).tolist()
    verdict = c.verdict
    for i, rows, off in zip(rej.tolist(), c.params[rej].tolist(), bounded):
        reasons: list[str] = []
        if off:
            reasons = _side_reasons(names, c.out_low[i], c.out_high[i], *BOUND_WORDS)
        elif c.beyond_low is not None and c.beyond_high is not None:
            reasons = _side_reasons(names if data_names is None else data_names, c.beyond_low[i], c.beyond_high[i], *DATA_WORDS)
        violated: tuple[Violation, ...] = ()
        m = s = None
        drivers: tuple[tuple[str, float], ...] = ()
        if not off and verdict is not None and not verdict.accepted[i]:  # R's literals too where F's data range rejected it
            v = verdict.verdict(i)
            reasons += list(v.reasons)
            violated = v.violated
        elif c.risky is not None and c.risk is not None and c.bound is not None and c.risky[i]:
            reasons.append(risk_reason(float(c.risk[i]), c.bound, None))
        elif i in f_info:
            m, s, drivers = f_info[i]
            reasons.append(f_rejection_reason(m, s, tau, drivers) if f_low[i] else f"{OUTRANKED} (F = {m:.2f} ± {s:.2f})")
        out.append(Rejection(offset + i, dict(zip(names, rows)), tuple(reasons), violated, m, s, drivers))
    return out
