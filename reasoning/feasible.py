"""Where literals hold, as intervals: on a relation's quantity, and on one driving parameter.

A quantity may be any expression the spec language allows (``min``, ``max``, ``abs``, products),
so "which values of dy make ``inside_y`` and ``not centered_y`` hold" is found by search, not by
assuming a slope: the vectorised grounding is evaluated on a fine grid over the parameter's
bounds (one numpy pass), the edges of each run of grid points where every literal holds are
refined by bisection (all edges at once), and the union of sub-intervals is returned.
Counterfactuals and corrections choose points inside with a margin; clingo verifies each.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from execplain.rules.relations import environment, relation_codes
from execplain.rules.spec import ActionSpec, Relation

__all__ = [
    "Intervals",
    "quantity_intervals",
    "margin_of",
    "intersect",
    "nearest_point",
    "default_margin",
    "shrink",
    "literals_hold",
    "holding_intervals",
    "GRID_POINTS",
    "REFINE_POINTS",
    "REFINE_ROUNDS",
]

Intervals = list[tuple[float, float]]
INF = math.inf
GRID_POINTS = 2049  # grid over a parameter's bounds: 0.4 mm spacing on the shipped 0.8 m ranges
REFINE_POINTS = 32  # edge refinement: each round splits every edge's bracket in 32 (five bisection steps at once)
REFINE_ROUNDS = 3  # 32**3 = 32768: edges to spacing / 32768 (12 nm on 0.8 m) in three vectorised groundings
LiteralCodes = Sequence[tuple[int, int]]  # (relation index, value code) pairs
_UNIT_MARGIN = {"m": 0.01, "s": 0.05, "rad": 0.02}


def default_margin(unit: str) -> float:
    """The safety margin counterfactuals keep inside a region, by the parameter's unit (1 cm, 0.05 s, ...)."""
    return _UNIT_MARGIN.get(unit, 1e-3)


def quantity_intervals(relation: Relation, code: int, margin: float = 0.0) -> Intervals:
    """The set of quantity values q for which ``relation`` takes value ``code``, shrunk by ``margin``."""
    if relation.op is None:
        edges = [-INF, *relation.cuts, INF]
        lo, hi = edges[code], edges[code + 1]
        out = [(lo + margin if lo > -INF else lo, hi - margin if hi < INF else hi)]
        return [(a, b) for a, b in out if a <= b]
    t = float(relation.threshold)  # type: ignore[arg-type]  # boolean relations always have one
    if relation.op in ("<", "<="):
        out = [(-INF, t - margin)] if code else [(t + margin, INF)]
    elif relation.op in (">", ">="):
        out = [(t + margin, INF)] if code else [(-INF, t - margin)]
    else:  # abs<= / abs<
        out = [(-t + margin, t - margin)] if code else [(-INF, -t - margin), (t + margin, INF)]
    return [(a, b) for a, b in out if a <= b]


def margin_of(relation: Relation, code: int, q: float) -> float:
    """Signed distance of q to the boundary of the region where the relation takes ``code``:
    positive inside (the literal holds with that much room), negative outside."""
    regions = quantity_intervals(relation, code)
    if not regions:
        return -INF
    best = -INF
    for lo, hi in regions:
        best = max(best, min(q - lo, hi - q))
    return float(best)


def intersect(a: Intervals, b: Intervals) -> Intervals:
    out = []
    for lo1, hi1 in a:
        for lo2, hi2 in b:
            lo, hi = max(lo1, lo2), min(hi1, hi2)
            if lo <= hi:
                out.append((lo, hi))
    return sorted(out)


def nearest_point(intervals: Intervals, x: float) -> float | None:
    """The point of the union nearest to x (x itself when inside), None when empty."""
    best, dist = None, INF
    for lo, hi in intervals:
        p = float(np.clip(x, lo, hi))
        if abs(p - x) < dist:
            best, dist = p, abs(p - x)
    return best


def shrink(intervals: Intervals, margin: float) -> Intervals:
    """Keep a safety margin inside each interval: min(margin, a quarter of its width) per end,
    so strict boundaries (p_x < min(B_x)) are never proposed and thin regions stay non-empty."""
    out = []
    for lo, hi in intervals:
        m = min(margin, (hi - lo) / 4) if np.isfinite(hi - lo) else margin
        out.append((lo + m if np.isfinite(lo) else lo, hi - m if np.isfinite(hi) else hi))
    return out


def literals_hold(
    spec: ActionSpec,
    context: Mapping[str, np.ndarray],
    rows: np.ndarray,
    literals: LiteralCodes,
    grounding: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """(n,) bool: whether every literal holds at each parameter row (n, p), one vectorised grounding
    (``grounding``: the context's compiled one for exactly the literals' relations in their order,
    :meth:`execplain.reasoning.plan.SamplingPlan.grounding`, the same codes)."""
    n = rows.shape[0]
    ok = np.ones(n, dtype=bool)
    if not literals:
        return ok
    if grounding is not None:
        with np.errstate(all="ignore"):
            states = grounding(rows)
        for i, (_, code) in enumerate(literals):  # one column at a time: a reduction along a short axis is slow
            ok &= states[:, i] == code
        return ok
    env = environment(spec, context, rows)
    with np.errstate(all="ignore"):  # sqrt of a negative quantity is NaN: the literal fails there
        for j, code in literals:
            rel = spec.relations[j]
            q = np.broadcast_to(np.asarray(rel.expr(env), dtype=float), (n,))
            ok &= np.asarray(relation_codes(rel, q)) == code
    return ok


@functools.lru_cache(maxsize=256)
def _grid(low: float, high: float, points: int) -> np.ndarray:
    """np.linspace(low, high, points), read-only and computed once per parameter's bounds."""
    grid = np.linspace(low, high, points)
    grid.flags.writeable = False
    return grid


_FRAC = np.linspace(0.0, 1.0, REFINE_POINTS + 1)
_FRAC.flags.writeable = False


def holding_intervals(
    spec: ActionSpec,
    context: Mapping[str, np.ndarray],
    vector: np.ndarray,
    index: int,
    literals: LiteralCodes,
    *,
    points: int = GRID_POINTS,
    rounds: int = REFINE_ROUNDS,
    grounding: Callable[[np.ndarray], np.ndarray] | None = None,
) -> Intervals:
    """The sub-intervals of parameter ``index``'s bounds where every literal holds, the other
    parameters fixed at ``vector``: grid search, then each edge's bracket refined by ``rounds``
    of 32-way section (bisection, five halvings per grounding).

    Regions narrower than the grid spacing may be missed; every end returned is on the side
    where the literals hold."""
    par = spec.parameters[index]
    grid = _grid(par.low, par.high, points)
    rows = np.repeat(np.asarray(vector, dtype=float)[None, :], points, axis=0)
    rows[:, index] = grid
    ok = literals_hold(spec, context, rows, literals, grounding)
    if ok.all():
        return [(par.low, par.high)]
    if not ok.any():
        return []
    step = np.diff(ok.astype(np.int8))
    starts = np.flatnonzero(step == 1) + 1  # first good point of a run (after a bad one)
    ends = np.flatnonzero(step == -1)  # last good point of a run (before a bad one)
    # refine every interior edge at once: ``good`` keeps the side where the literals hold
    good = np.concatenate([grid[starts], grid[ends]])
    bad = np.concatenate([grid[starts - 1], grid[ends + 1]])
    frac = _FRAC  # 0: the good end, 1: the bad end
    probe = np.repeat(np.asarray(vector, dtype=float)[None, :], good.size * (REFINE_POINTS - 1), axis=0)
    rows_of = np.arange(good.size)
    for _ in range(rounds):
        pts = good[:, None] + (bad - good)[:, None] * frac[None, :]  # (edges, REFINE_POINTS + 1)
        probe[:, index] = pts[:, 1:-1].ravel()
        holds = np.ones(pts.shape, dtype=bool)
        holds[:, -1] = False
        holds[:, 1:-1] = literals_hold(spec, context, probe, literals, grounding).reshape(good.size, REFINE_POINTS - 1)
        first_bad = np.argmax(~holds, axis=1)  # the first failing point seen from the good end
        good, bad = pts[rows_of, first_bad - 1], pts[rows_of, first_bad]
    lo_edges = list(good[: starts.size])
    hi_edges = list(good[starts.size :])
    if ok[0]:
        lo_edges.insert(0, par.low)
    if ok[-1]:
        hi_edges.append(par.high)
    return [(float(lo), float(hi)) for lo, hi in zip(lo_edges, hi_edges)]
