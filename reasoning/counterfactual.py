"""Counterfactual fixes: the smallest parameter change that makes every precondition of the mode
hold, through the spec's relation-to-parameter causes, never touching constrained dimensions.

Each literal's quantity is mapped to an interval set on its driving parameter (exact for the
affine quantities of the shipped specs: the slope is measured by finite differences), the sets
of one parameter are intersected with its bounds and the nearest point is taken with a safety
margin. Every proposal is re-verified by clingo before it is returned.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from rules.relations import environment, quantities

from .feasible import Intervals, default_margin, intersect, nearest_point, quantity_intervals
from .grounding import Grounding, ModelView
from .verify import literal_key

__all__ = ["Counterfactual", "counterfactual", "parameter_regions"]


@dataclass(frozen=True)
class Counterfactual:
    """A fix (or why there is none): new parameters, clingo's re-verification, F at the fix."""

    parameters: dict[str, float] | None
    verified: bool
    success_mean: float | None
    success_std: float | None
    changed: dict[str, float]  # parameter -> change
    impossible: tuple[str, ...] = ()  # literal keys no parameter change can satisfy
    reason: str = ""

    def to_json(self) -> dict[str, Any] | None:
        if self.parameters is None:
            return None
        return {"parameters": self.parameters, "verified": self.verified, "success_mean": self.success_mean,
                "success_std": self.success_std, "changed": self.changed}


def _slopes(model: ModelView, g: Grounding, vector: np.ndarray) -> np.ndarray:
    """dq/dp (k, p) by unit finite differences around ``vector`` (exact for affine quantities)."""
    spec = model.spec
    p = vector.size
    rows = np.repeat(vector[None, :], p + 1, axis=0)
    rows[1:] += np.eye(p)
    env = environment(spec, {f.name: g.env[f.name] for f in spec.context}, rows)
    q = quantities(spec, env)
    return (q[1:] - q[:1]).T


def parameter_regions(model: ModelView, g: Grounding, vector: np.ndarray, mode: str,
                      only: set[str] | None = None) -> tuple[dict[int, Intervals], list[str], set[int]]:
    """For each parameter, where all the mode's literals it drives hold, intersected with its
    bounds (exact, no margin); the literal keys that no parameter drives and that are violated
    now; and the parameters that drive a violated literal."""
    spec = model.spec
    slopes = _slopes(model, g, vector)
    q0 = g.quantities[0]
    regions: dict[int, Intervals] = {}
    impossible: list[str] = []
    to_move: set[int] = set()
    for lit in model.literals(mode):
        j = spec.relation_index(lit.relation)
        rel = spec.relations[j]
        code = rel.code_of(lit.value)
        drivers = [spec.parameter_names.index(d) for d in rel.parameters if only is None or d in only]
        if int(g.states[0, j]) != code and not drivers:
            impossible.append(literal_key(rel.name, rel.json_value(code)))
            continue
        if int(g.states[0, j]) != code:
            to_move.update(drivers)
        for pi in drivers:
            a = slopes[j, pi]
            if a == 0:
                continue
            q_regions = quantity_intervals(rel, code)
            p_regions = []
            for lo, hi in q_regions:  # q = q0 + a (p - p0)
                plo, phi = vector[pi] + (lo - q0[j]) / a, vector[pi] + (hi - q0[j]) / a
                p_regions.append((min(plo, phi), max(plo, phi)))
            par = spec.parameters[pi]
            base = regions.get(pi, [(par.low, par.high)])
            regions[pi] = intersect(base, sorted(p_regions))
    return regions, impossible, to_move


def shrink(intervals: Intervals, margin: float) -> Intervals:
    """Keep a safety margin inside each interval: min(margin, a quarter of its width) per end,
    so strict boundaries (p_x < min(B_x)) are never proposed and thin regions stay non-empty."""
    out = []
    for lo, hi in intervals:
        m = min(margin, (hi - lo) / 4) if np.isfinite(hi - lo) else margin
        out.append((lo + m if np.isfinite(lo) else lo, hi - m if np.isfinite(hi) else hi))
    return out


def counterfactual(model: ModelView, g: Grounding, vector: np.ndarray, mode: str) -> Counterfactual:
    """The smallest change of the free parameters making the mode's preconditions hold, verified."""
    spec = model.spec
    regions, impossible, to_move = parameter_regions(model, g, vector, mode)
    if impossible:
        return Counterfactual(None, False, None, None, {}, tuple(impossible),
                              "no change of the parameters can satisfy " + ", ".join(impossible)
                              + ": it depends on the context only")
    new = vector.copy()
    for pi in sorted(to_move):  # parameters whose literals all hold stay as they are
        ints = shrink(regions.get(pi, []), default_margin(spec.parameters[pi].unit))
        point = nearest_point(ints, float(vector[pi]))
        if point is None:
            return Counterfactual(None, False, None, None, {}, (), f"no value of {spec.parameter_names[pi]} within its bounds satisfies every literal it drives")
        new[pi] = point
    ctx = {f.name: g.env[f.name] for f in spec.context}
    g2 = model.ground(ctx, new[None, :])
    verdict = model.checker().check_one(g2.states[0], g2.mode)
    mean, std = model.success_model.predict(g2.features)
    changed = {n: float(new[i] - vector[i]) for i, n in enumerate(spec.parameter_names) if new[i] != vector[i]}
    params = {n: float(v) for n, v in zip(spec.parameter_names, new)}
    reason = "" if verdict.accepted else "the proposal was rejected by clingo: " + ", ".join(verdict.reasons)
    return Counterfactual(params, verdict.accepted, float(mean[0]), float(std[0]), changed, (), reason)
