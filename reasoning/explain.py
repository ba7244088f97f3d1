"""Why accepted / why rejected: per literal the expected and observed value (from clingo's
model), the quantity behind it in the action's units, its margin, a sentence, and for a
rejection the verified counterfactual fix."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from rules.vocabulary import Value, Violation
from rules.words import literal_text

from .counterfactual import Counterfactual, counterfactual
from .feasible import margin_of
from .grounding import ModelView

__all__ = ["LiteralExplanation", "Explanation", "explain", "format_quantity"]


def format_quantity(value: float, unit: str) -> str:
    """Human units: metres below 1 m as cm, seconds with two decimals."""
    if unit == "m" and abs(value) < 1.0:
        return f"{value * 100:+.1f} cm"
    if unit == "s":
        return f"{value:.2f} s"
    return f"{value:+.3f} {unit}".strip()


@dataclass(frozen=True)
class LiteralExplanation:
    relation: str
    expected: Value
    actual: Value
    holds: bool
    quantity: dict[str, Any]
    margin: float
    text: str

    def to_json(self) -> dict[str, Any]:
        return {"relation": self.relation, "expected": self.expected, "actual": self.actual, "holds": self.holds,
                "quantity": self.quantity, "margin": self.margin, "text": self.text}


@dataclass(frozen=True)
class Explanation:
    accepted: bool
    mode: str
    literals: tuple[LiteralExplanation, ...]
    violated: tuple[Violation, ...]
    counterfactual: Counterfactual | None
    success_mean: float
    success_std: float
    text: str
    mode_quantity: dict[str, Any] | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "accepted": self.accepted,
            "mode": self.mode,
            "mode_quantity": self.mode_quantity,
            "literals": [l.to_json() for l in self.literals],
            "violated": [{**v.to_json(), "atom": v.to_asp()} for v in self.violated],
            "counterfactual": self.counterfactual.to_json() if self.counterfactual else None,
            "counterfactual_note": (self.counterfactual.reason if self.counterfactual else ""),
            "success_mean": self.success_mean,
            "success_std": self.success_std,
            "text": self.text,
        }


def _sentence(spec: Any, rel: Any, expected: bool | str, actual: bool | str, q: float, holds: bool, margin: float) -> str:
    observed = literal_text(spec, rel.name, actual)
    qty = f"{rel.quantity} = {format_quantity(q, rel.unit)}"
    if holds:
        return f"{observed} ({qty}, margin {format_quantity(margin, rel.unit).lstrip('+')})"
    return f"{observed} ({qty}); the model requires that {literal_text(spec, rel.name, expected)}"


def explain(model: ModelView, context: Mapping[str, Any], parameters: Mapping[str, Any], *,
            with_counterfactual: bool = True) -> Explanation:
    """Explain clingo's verdict on one (context, parameters) under ``model``."""
    spec = model.spec
    ev = model.evaluate(context, parameters)
    vector, g, mode, verdict = ev.vector, ev.grounding, ev.mode, ev.verdict
    mean, std = model.success_model.predict(g.features)
    satisfied = {r for r, _ in verdict.satisfied}
    literals = []
    for lit in model.literals(mode):
        j = spec.relation_index(lit.relation)
        rel = spec.relations[j]
        actual = verdict.observed[rel.name]  # the observed value as clingo's model has it
        holds = rel.name in satisfied
        q = float(g.quantities[0, j])
        margin = margin_of(rel, rel.code_of(lit.value), q)
        literals.append(LiteralExplanation(rel.name, lit.value, actual, holds,
                                           {"name": rel.quantity, "value": q, "unit": rel.unit}, margin,
                                           _sentence(spec, rel, lit.value, actual, q, holds, margin)))
    violated = verdict.violated
    cf = counterfactual(model, g, vector, mode) if (with_counterfactual and not verdict.accepted) else None
    mq = None
    if spec.mode is not None and g.mode_quantity is not None:
        mq = {"name": spec.mode.quantity, "value": g.mode_quantity, "unit": spec.mode.unit}
    text = _summary(spec, verdict.accepted, mode, literals, cf, float(mean[0]), float(std[0]), mq)
    return Explanation(verdict.accepted, mode, tuple(literals), violated, cf, float(mean[0]), float(std[0]), text, mq)


def _summary(spec: Any, accepted: bool, mode: str, literals: list[LiteralExplanation], cf: Counterfactual | None,
             mean: float, std: float, mq: dict[str, Any] | None) -> str:
    where = f"mode {mode}" + (f" ({spec.mode.name} {format_quantity(mq['value'], mq['unit']).lstrip('+')})" if mq else "")
    lines = []
    if accepted:
        lines.append(f"Accepted in {where}: all {len(literals)} preconditions hold; F predicts success {mean:.2f} ± {std:.2f}.")
        tight = min(literals, key=lambda l: l.margin, default=None)
        if tight is not None and np.isfinite(tight.margin):
            lines.append(f"Closest to failing: {tight.relation} ({tight.text}).")
    else:
        bad = [l for l in literals if not l.holds]
        lines.append(f"Rejected in {where}: {len(bad)} of {len(literals)} preconditions violated; F predicts success {mean:.2f} ± {std:.2f}.")
        lines += [f"- {l.text}." for l in bad]
        if cf is not None:
            if cf.parameters is not None:
                change = ", ".join(f"{k} {format_quantity(v, spec.parameters[spec.parameter_names.index(k)].unit)}" for k, v in cf.changed.items())
                state = "verified by clingo" if cf.verified else "NOT accepted by clingo"
                lines.append(f"Fix: change {change} ({state}; F predicts {cf.success_mean:.2f}).")
            else:
                lines.append(f"No fix: {cf.reason}.")
    return "\n".join(lines)
