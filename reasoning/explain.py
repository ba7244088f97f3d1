"""Why accepted / why rejected: per literal the expected and observed value (from clingo's
model), the quantity behind it in the action's units, its margin, a sentence, and for a
rejection the verified counterfactual fix.

Accepted means executable: R holds, every parameter lies within its bounds, every quantity and
F's value are finite numbers and, where the model has a severity model S, the predicted severe
risk is within ``max_severe_risk``; each refusal beyond R's literals is a sentence in
``refusals``. A literal whose quantity is not finite is violated (its value null, margin 0)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from execplain.rules.relations import feature_jacobian
from execplain.rules.vocabulary import Value, Violation
from execplain.rules.words import literal_text

from .admissible import bounds_reasons, finite_predict, nonfinite_reason
from .counterfactual import Counterfactual, counterfactual
from .feasible import margin_of
from .features import features_at, parameter_drivers
from .grounding import ModelView
from .ranking import outside_features, outside_range
from .sample import check_tau, f_drivers, f_rejection_reason
from .severity import DEFAULT_MAX_SEVERE_RISK, check_max_severe_risk, risk_reason, severe_neighbours, severe_risk

__all__ = ["LiteralExplanation", "Explanation", "SuccessCheck", "explain", "success_check", "format_quantity", "format_change"]


def _rounded(value: float, digits: int) -> float:
    """``value`` rounded as it will be printed, with -0.0 as 0.0 (no "-0.0 cm" for -0.0004 m)."""
    return round(value, digits) + 0.0


def format_quantity(value: float, unit: str) -> str:
    """Human units: metres below 1 m as cm, seconds with two decimals."""
    if unit == "m" and abs(value) < 1.0:
        return f"{_rounded(value * 100, 1):+.1f} cm"
    if unit == "s":
        return f"{_rounded(value, 2):.2f} s"
    return f"{_rounded(value, 3):+.3f} {unit}".strip()


def format_change(value: float, unit: str) -> str:
    """A change of a parameter, always signed ("+0.55 s", "-4.0 cm"): unlike a duration, a change
    without its sign reads as the value to set."""
    return f"{_rounded(value, 2):+.2f} s" if unit == "s" else format_quantity(value, unit)


@dataclass(frozen=True)
class LiteralExplanation:
    relation: str
    expected: Value
    actual: Value
    holds: bool
    quantity: dict[str, Any]
    margin: float
    text: str
    finite: bool = True  # False: the quantity is not a finite number here (value null, margin 0, the literal violated)

    def to_json(self) -> dict[str, Any]:
        return {
            "relation": self.relation,
            "expected": self.expected,
            "actual": self.actual,
            "holds": self.holds,
            "quantity": self.quantity,
            "margin": self.margin,
            "finite": self.finite,
            "text": self.text,
        }


@dataclass(frozen=True)
class SuccessCheck:
    """F's verdict beside R's: its mean and std at the parameters against tau, and the
    parameters that move F most per length scale (with the sign that raises it)."""

    mean: float
    std: float
    tau: float
    drivers: tuple[tuple[str, float], ...]

    @property
    def meets_tau(self) -> bool:
        return self.mean >= self.tau

    def to_json(self) -> dict[str, Any]:
        return {
            "mean": self.mean,
            "std": self.std,
            "tau": self.tau,
            "meets_tau": self.meets_tau,
            "drivers": [{"parameter": n, "gradient_per_length_scale": g} for n, g in self.drivers],
        }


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
    success: SuccessCheck | None = None
    outside_data: tuple[dict[str, Any], ...] = ()  # parameters outside F's data range (guided would not sample them)
    refusals: tuple[str, ...] = ()  # why not accepted beyond R's literals: bounds, non-finite numbers, severe risk
    severe_risk: float | None = None  # S's predicted severe risk (None: the model has no S, or the parameters are out of the spec)
    max_severe_risk: float | None = None  # the bound the risk was judged against (None: none)

    @property
    def f_doubts(self) -> bool:
        """R accepts but F's mean is below tau: ``guided`` would not return these parameters."""
        return self.accepted and self.success is not None and not self.success.meets_tau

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
            "success_check": self.success.to_json() if self.success else None,
            "f_doubts": self.f_doubts,
            "outside_data": list(self.outside_data),
            "refusals": list(self.refusals),
            "severe_risk": self.severe_risk,
            "max_severe_risk": self.max_severe_risk,
            "text": self.text,
        }


def _sentence(spec: Any, rel: Any, expected: bool | str, actual: bool | str, q: float, holds: bool, margin: float) -> str:
    observed = literal_text(spec, rel.name, actual)
    qty = f"{rel.quantity} = {format_quantity(q, rel.unit)}"
    if holds:
        return f"{observed} ({qty}, margin {format_quantity(margin, rel.unit).lstrip('+')})"
    return f"{observed} ({qty}); the model requires that {literal_text(spec, rel.name, expected)}"


def success_check(
    model: ModelView,
    features: np.ndarray,
    tau: float,
    jacobian: np.ndarray | None = None,
    prediction: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> SuccessCheck:
    """F's mean, std and drivers at one feature vector (1, w), against tau; ``jacobian`` (1, w, p)
    dX/dP there, which a spec with mixed features needs (drivers per parameter by the chain rule).
    Where F's value is not finite: F's prior and no drivers (:func:`execplain.reasoning.admissible.finite_predict`;
    ``prediction``: its answer, where the caller has it)."""
    sm, spec = model.success_model, model.spec
    mean, std, fine = finite_predict(sm, features) if prediction is None else prediction
    if not fine[0]:
        return SuccessCheck(float(mean[0]), float(std[0]), float(tau), ())
    with np.errstate(all="ignore"):  # far from F's data the gradient can overflow: such drivers are dropped
        if spec.mixed:
            if jacobian is None:
                raise ValueError("success_check needs dX/dP for a spec with mixed features")
            drivers = parameter_drivers(sm, features, jacobian, spec.parameter_names)[0]
        else:
            drivers = f_drivers(sm, features, list(spec.parameter_dims), spec.parameter_names)[0]
    drivers = tuple((n, g) for n, g in drivers if np.isfinite(g))
    return SuccessCheck(float(mean[0]), float(std[0]), float(tau), drivers)


def explain(
    model: ModelView,
    context: Mapping[str, Any],
    parameters: Mapping[str, Any],
    *,
    with_counterfactual: bool = True,
    tau: float = 0.5,
    max_severe_risk: float | None = DEFAULT_MAX_SEVERE_RISK,
) -> Explanation:
    """Explain clingo's verdict on one (context, parameters) under ``model``, and F's beside it
    (``tau``: the success F must predict for ``guided`` to return these parameters); where the
    model has a severity model S, parameters whose severe risk exceeds ``max_severe_risk``
    (default guided's 0.25; None: no bound) are not accepted, and the explanation says why."""
    tau = check_tau(tau)
    bound = check_max_severe_risk(max_severe_risk)
    spec = model.spec
    ev = model.evaluate(context, parameters)
    vector, g, mode, verdict = ev.vector, ev.grounding, ev.mode, ev.verdict
    with np.errstate(all="ignore"):  # a user's expression may overflow here; non-finite values are reasons below
        jac = feature_jacobian(spec, g.env) if spec.mixed else None
    prediction = finite_predict(model.success_model, g.features)
    check = success_check(model, g.features, tau, jac, prediction)
    satisfied = {r for r, _ in verdict.satisfied}
    literals = []
    violated = list(verdict.violated)
    for lit in model.literals(mode):
        j = spec.relation_index(lit.relation)
        rel = spec.relations[j]
        actual = verdict.observed[rel.name]  # the observed value as clingo's model has it
        q = float(g.quantities[0, j])
        finite = bool(np.isfinite(q))
        holds = rel.name in satisfied and finite
        if finite:
            margin = margin_of(rel, rel.code_of(lit.value), q)
            text = _sentence(spec, rel, lit.value, actual, q, holds, margin)
        else:  # no comparison holds for a non-finite number: the literal is violated, whatever clingo read into the state
            margin = 0.0
            text = f"{rel.quantity} is not a finite number here; the model requires that {literal_text(spec, rel.name, lit.value)}"
            if rel.name in satisfied:
                violated.append(Violation(rel.name, lit.value, actual))
        literals.append(
            LiteralExplanation(
                rel.name,
                lit.value,
                actual,
                holds,
                {"name": rel.quantity, "value": q if finite else None, "unit": rel.unit},
                margin,
                text,
                finite,
            )
        )
    r_accepts = verdict.accepted and all(l.finite for l in literals)
    refusals = bounds_reasons(spec, vector)
    if not prediction[2][0]:  # a feature, or F's value there, is not a finite number
        refusals.append(nonfinite_reason(spec, g.features[0]))
    risk = None
    S = getattr(model, "severity_model", None)
    if S is not None and not refusals:  # out of the spec: already refused, and S's value there says nothing
        risk = float(severe_risk(S, g.features)[0])
        if bound is not None and risk > bound:
            refusals.append(risk_reason(risk, bound, severe_neighbours(S, g.features[0])))
    accepted = r_accepts and not refusals
    cf = counterfactual(model, g, vector, mode) if (with_counterfactual and not verdict.accepted) else None
    mq = None
    if spec.mode is not None and g.mode_quantity is not None:
        mq = {"name": spec.mode.quantity, "value": g.mode_quantity, "unit": spec.mode.unit}
    outside = outside_model_data(model, ev.context, vector.tolist())
    fix_outside = (
        []
        if cf is None or cf.parameters is None
        else outside_model_data(model, ev.context, [float(cf.parameters[n]) for n in spec.parameter_names])
    )
    text = _summary(spec, r_accepts, mode, literals, cf, check, mq, fix_outside, refusals) + _data_note(spec, outside)
    if risk is not None:
        text += f"\nS predicts severe risk {risk:.2f}" + ("." if bound is None else f" (max_severe_risk {bound:g}).")
    return Explanation(
        accepted,
        mode,
        tuple(literals),
        tuple(violated),
        cf,
        check.mean,
        check.std,
        text,
        mq,
        check,
        tuple(outside),
        tuple(refusals),
        risk,
        bound,
    )


def outside_model_data(model: ModelView, context: Mapping[str, np.ndarray], values: list[float]) -> list[dict[str, Any]]:
    """Where one parameter vector (in a parsed context) lies outside F's training data: its
    parameters (:func:`execplain.reasoning.ranking.outside_range`), or for mixed features the features they
    drive (:func:`execplain.reasoning.ranking.outside_features`), for parameters within their bounds."""
    plan, spec = model.plan, model.spec
    if not plan.mixed:
        return outside_range(spec, values, plan.data_range)
    if not all(q.low <= v <= q.high for q, v in zip(spec.parameters, values)):
        return []
    return outside_features(spec, features_at(spec, context, np.asarray([values]))[0], plan.fdims, plan.data_range)


def _data_note(spec: Any, outside: list[dict[str, Any]]) -> str:
    """A line per parameter within its bounds but outside the range of F's training data (every
    experience F conditions on, failures included): F's value there is extrapolated, and
    ``guided`` by default (``within_data``) does not sample there."""
    units = {q.name: q.unit for q in spec.parameters} | {f.name: f.unit for f in spec.features if f.is_mixed}
    return "".join(
        f"\nNote: {o['parameter']} = {format_quantity(o['value'], units[o['parameter']]).lstrip('+')} is outside the range the "
        f"robot tried [{format_quantity(o['low'], units[o['parameter']]).lstrip('+')}, "
        f"{format_quantity(o['high'], units[o['parameter']]).lstrip('+')}]: F's value there is extrapolated, and guided by "
        "default does not sample there."
        for o in outside
    )


def beyond_data_words(outside: list[dict[str, Any]]) -> str:
    """'; outside the range the robot tried (dx): guided would not sample it' for a fix or correction, or ''."""
    return (
        ""
        if not outside
        else f"; outside the range the robot tried ({', '.join(o['parameter'] for o in outside)}): guided would not sample it"
    )


def _summary(
    spec: Any,
    accepted: bool,
    mode: str,
    literals: list[LiteralExplanation],
    cf: Counterfactual | None,
    check: SuccessCheck,
    mq: dict[str, Any] | None,
    fix_outside: list[dict[str, Any]] | None = None,
    refusals: list[str] | None = None,
) -> str:
    mean, std = check.mean, check.std
    where = f"mode {mode}" + (f" ({spec.mode.name} {format_quantity(mq['value'], mq['unit']).lstrip('+')})" if mq else "")
    lines = []
    if accepted and refusals:  # R holds, but the parameters are out of the spec, not finite or too risky
        lines.append(
            f"Rejected in {where}: all {len(literals)} preconditions hold, but {'; '.join(refusals)}; F predicts success {mean:.2f} ± {std:.2f}."
        )
    elif accepted:
        lines.append(f"Accepted in {where}: all {len(literals)} preconditions hold; F predicts success {mean:.2f} ± {std:.2f}.")
        tight = min(literals, key=lambda l: l.margin, default=None)
        if tight is not None and np.isfinite(tight.margin):
            lines.append(f"Closest to failing: {tight.relation} ({tight.text}).")
        if not check.meets_tau:
            lines.append(
                f"But F doubts it: {f_rejection_reason(mean, std, check.tau, check.drivers)}; "
                "the guided sampler would not return these parameters."
            )
    else:
        bad = [l for l in literals if not l.holds]
        lines.append(
            f"Rejected in {where}: {len(bad)} of {len(literals)} preconditions violated; F predicts success {mean:.2f} ± {std:.2f}."
        )
        lines += [f"- {l.text}." for l in bad] + [f"- {r}." for r in refusals or []]
        if cf is not None:
            if cf.parameters is not None:
                change = ", ".join(
                    f"{k} {format_change(v, spec.parameters[spec.parameter_names.index(k)].unit)}" for k, v in cf.changed.items()
                )
                state = "verified by clingo" if cf.verified else "NOT accepted by clingo"
                doubt = (
                    (f", below tau {check.tau:g}: R's smallest fix, but F expects it to fail too; sample for parameters both accept")
                    if cf.success_mean is not None and cf.success_mean < check.tau
                    else ""
                )
                lines.append(
                    f"Fix: change {change} ({state}; F predicts {cf.success_mean:.2f}{doubt}{beyond_data_words(fix_outside or [])})."
                )
            else:
                lines.append(f"No fix: {cf.reason}.")
    return "\n".join(lines)
