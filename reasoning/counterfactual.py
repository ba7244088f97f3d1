"""Counterfactual fixes: the smallest parameter change that makes every precondition of the mode
hold, through the spec's relation-to-parameter causes, never touching constrained dimensions.

For each parameter that drives a violated literal, the sub-intervals of its bounds where all the
literals it drives hold are searched (:func:`execplain.reasoning.feasible.holding_intervals`: a grid over
the vectorised grounding, edges refined by bisection), so any expression works (``min``, ``abs``,
products), not only monotone ones; the nearest point is taken with a safety margin. Relations
driven by several parameters are settled in a few rounds, one parameter at a time. A proposal is
returned only if clingo accepts it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .feasible import Intervals, default_margin, holding_intervals, nearest_point, shrink
from .grounding import Grounding, ModelView
from .verify import literal_key

__all__ = ["Counterfactual", "counterfactual", "parameter_regions", "shrink"]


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
        return {
            "parameters": self.parameters,
            "verified": self.verified,
            "success_mean": self.success_mean,
            "success_std": self.success_std,
            "changed": self.changed,
        }


def _context(model: ModelView, g: Grounding) -> dict[str, np.ndarray]:
    return {f.name: g.env[f.name] for f in model.spec.context}


def _mode_literals(model: ModelView, mode: str) -> list[tuple[int, int]]:
    """The mode's preconditions as (relation index, value code) pairs."""
    spec = model.spec
    out = []
    for lit in model.literals(mode):
        j = spec.relation_index(lit.relation)
        out.append((j, spec.relations[j].code_of(lit.value)))
    return out


def _driven_by(model: ModelView, literals: list[tuple[int, int]], index: int) -> list[tuple[int, int]]:
    name = model.spec.parameter_names[index]
    return [(j, c) for j, c in literals if name in model.spec.relations[j].parameters]


def parameter_regions(
    model: ModelView, g: Grounding, vector: np.ndarray, mode: str, only: set[str] | None = None
) -> tuple[dict[int, Intervals], list[str], set[int]]:
    """Where all the mode's literals a parameter drives hold (the others fixed at ``vector``),
    within its bounds, exact to the bisection (no margin), for the parameters in ``only`` (default:
    those driving a violated literal); the violated literal keys no allowed parameter drives; and
    the parameters that drive a violated literal."""
    spec = model.spec
    literals = _mode_literals(model, mode)
    impossible, to_move = _violations(model, g, literals, only)
    wanted = to_move if only is None else {spec.parameter_names.index(n) for n in only}
    ctx = _context(model, g)
    regions = {pi: _holding(model, ctx, vector, pi, _driven_by(model, literals, pi)) for pi in sorted(wanted)}
    return regions, impossible, to_move


def _holding(model: ModelView, ctx: dict[str, np.ndarray], vector: np.ndarray, index: int, literals: list[tuple[int, int]]) -> Intervals:
    """:func:`execplain.reasoning.feasible.holding_intervals` on the plan's grounding of exactly these literals' relations."""
    grounding = model.plan.grounding(ctx, tuple(j for j, _ in literals)) if literals else None
    return holding_intervals(model.spec, ctx, vector, index, literals, grounding=grounding)


def _violations(model: ModelView, g: Grounding, literals: list[tuple[int, int]], only: set[str] | None) -> tuple[list[str], set[int]]:
    """The violated literal keys no allowed parameter drives, and the parameters driving a violated literal."""
    spec = model.spec
    impossible: list[str] = []
    to_move: set[int] = set()
    for j, code in literals:
        rel = spec.relations[j]
        if int(g.states[0, j]) == code:
            continue
        drivers = [spec.parameter_names.index(d) for d in rel.parameters if only is None or d in only]
        if not drivers:
            impossible.append(literal_key(rel.name, json_value_name(rel, code)))
        to_move.update(drivers)
    return impossible, to_move


def json_value_name(rel: Any, code: int) -> str:
    """The ASP value name of a code (``true``/``false`` or the ordinal value)."""
    return ("false", "true")[code] if rel.is_boolean else rel.values[code]


MAX_ROUNDS = 4  # rounds of moving one parameter at a time (relations driven by several parameters)


def counterfactual(model: ModelView, g: Grounding, vector: np.ndarray, mode: str) -> Counterfactual:
    """The nearest change of the free parameters (per parameter, with a margin) making the mode's
    preconditions hold; proposed only when clingo accepts it."""
    spec = model.spec
    literals = _mode_literals(model, mode)
    impossible, _ = _violations(model, g, literals, None)
    if impossible:
        return Counterfactual(
            None,
            False,
            None,
            None,
            {},
            tuple(impossible),
            "no change of the parameters can satisfy " + ", ".join(impossible) + ": it depends on the context only",
        )
    ctx = _context(model, g)
    grounding = model.plan.grounding(ctx)
    new = np.asarray(vector, dtype=float).copy()
    for round_ in range(MAX_ROUNDS):
        state = g.states[0] if round_ == 0 else grounding(new[None, :])[0]
        broken = [(j, c) for j, c in literals if int(state[j]) != c]
        if not broken:
            break
        movers = sorted({spec.parameter_names.index(d) for j, _ in broken for d in spec.relations[j].parameters})
        for pi in movers:  # parameters whose literals all hold stay as they are
            ints = shrink(_holding(model, ctx, new, pi, _driven_by(model, literals, pi)), default_margin(spec.parameters[pi].unit))
            point = nearest_point(ints, float(vector[pi]))
            if point is None:
                return Counterfactual(
                    None,
                    False,
                    None,
                    None,
                    {},
                    (),
                    f"no value of {spec.parameter_names[pi]} within its bounds satisfies every literal it drives",
                )
            new[pi] = point
    g2 = model.ground(ctx, new[None, :])
    verdict = model.checker().check_one(g2.states[0], g2.mode)
    changed = {n: float(new[i] - vector[i]) for i, n in enumerate(spec.parameter_names) if new[i] != vector[i]}
    if not verdict.accepted:  # never propose what clingo rejects
        moved = ", ".join(f"{k} = {new[spec.parameter_names.index(k)]:.4g}" for k in changed) or "no change"
        return Counterfactual(
            None, False, None, None, {}, (), f"the nearest candidate found ({moved}) is rejected by clingo: " + ", ".join(verdict.reasons)
        )
    mean, std = model.success_model.predict(g2.features)
    params = {n: float(v) for n, v in zip(spec.parameter_names, new)}
    return Counterfactual(params, True, float(mean[0]), float(std[0]), changed, (), "")
