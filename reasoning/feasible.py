"""Where a literal holds, as intervals: on a relation's quantity, and mapped onto one parameter.

Quantities of the shipped specs are affine in a single driving parameter, so "which values of dx
make `not centered_x` hold" is a union of intervals computed exactly; counterfactuals and
corrections use these sets and clingo then re-verifies every proposal.
"""
from __future__ import annotations

import math

import numpy as np

from rules.spec import Relation

__all__ = ["Intervals", "quantity_intervals", "margin_of", "intersect", "nearest_point", "default_margin"]

Intervals = list[tuple[float, float]]
INF = math.inf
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
