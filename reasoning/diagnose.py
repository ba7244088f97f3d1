"""Failure diagnosis of an executed, failed attempt, and a correction.

- By violation (consistency-based diagnosis): the executed state violates preconditions; the
  diagnoses are the minimal repairs clingo's optimisation finds under the domain axioms.
- By falsification (Mitrevski et al., ICRA 2021): the state satisfies the model, so the failure
  is blamed on the literals nearest to failing: each parameter is perturbed with a spread that
  grows until preconditions start to fail, over several seeded repetitions; literals seen in
  more than a confidence fraction of repetitions are the likely diagnoses.
- Correction: parameters moved away from the failure along the diagnosed parameters, accepted
  by clingo, with the highest success predicted by F, and (where the model has a severity model
  S) a severe risk within guided's bound.
- Severity: where the model has S, its predicted severe risk at the executed parameters, and
  whether the failure lay where the robot's severe failures were (the nearest executions).
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from execplain.rules.errors import InputError
from execplain.rules.experiences import SEVERITIES, json_text
from execplain.rules.relations import environment, features, ground
from execplain.rules.vocabulary import Condition
from execplain.rules.words import literal_text

from .admissible import bounds_reasons, finite_predict, nonfinite_reason
from .counterfactual import parameter_regions, shrink
from .explain import beyond_data_words, format_change, outside_model_data
from .feasible import default_margin
from .grounding import ModelView
from .sample import check_seed
from .severity import DEFAULT_MAX_SEVERE_RISK, risk_reason, severe_neighbours, severe_risk

F_DOUBT = 0.5  # below this F success (sample's default tau) a correction is flagged as one F expects to fail

__all__ = ["Diagnosis", "Cause", "Correction", "DiagnosisReport", "diagnose", "check_outcome", "MAX_ROUNDS"]

# spreads grow from 0.5 % of a parameter's range by ``growth`` until they cover it: 14 rounds at 1.5
MAX_ROUNDS = 20


@dataclass(frozen=True)
class Cause:
    """A candidate cause of the failure: the literals that should have held, how confident the
    diagnosis is, and the parameters that drive them."""

    literals: tuple[Condition, ...]  # what should have held
    confidence: float
    parameter: str | None
    parameters: tuple[str, ...]
    text: str
    direction: float = 0.0  # falsification: sign of the parameter change that breaks the literal

    def to_json(self) -> dict[str, Any]:
        return {
            "literals": [c.to_json() for c in self.literals],
            "confidence": self.confidence,
            "parameter": self.parameter,
            "parameters": list(self.parameters),
            "text": self.text,
        }


@dataclass(frozen=True)
class Correction:
    parameters: dict[str, float]
    success_mean: float
    success_std: float
    changed: dict[str, float]
    verified: bool
    severe_risk: float | None = None  # S's risk at the correction (None: the model has no S)

    def to_json(self) -> dict[str, Any]:
        return {
            "parameters": self.parameters,
            "success_mean": self.success_mean,
            "success_std": self.success_std,
            "changed": self.changed,
            "verified": self.verified,
            "severe_risk": self.severe_risk,
        }


@dataclass(frozen=True)
class Diagnosis:
    """The answer of :func:`diagnose`: the method used, the causes, a correction (or None), the
    text, and the elapsed time (reported, never used to stop the search)."""

    method: str  # "violation" | "falsification"
    mode: str
    diagnoses: tuple[Cause, ...]
    correction: Correction | None
    text: str
    seconds: float
    severe_risk: float | None = None  # S's risk at the executed parameters (None: no S, or out of the spec)
    refusals: tuple[str, ...] = ()  # the executed parameters outside the spec (bounds, non-finite values)

    def to_json(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "mode": self.mode,
            "diagnoses": [d.to_json() for d in self.diagnoses],
            "correction": self.correction.to_json() if self.correction else None,
            "severe_risk": self.severe_risk,
            "refusals": list(self.refusals),
            "text": self.text,
            "seconds": self.seconds,
        }


DiagnosisReport = Diagnosis  # the name before the Python API

OUTCOME_KEYS = ("success", "severity")


def check_outcome(outcome: Any) -> dict[str, Any] | None:
    """What the teacher saw of the failed execution, validated: ``{"success": false, "severity":
    "none"|"failure"|"severe"}``, both optional; a success is refused (nothing to diagnose)."""
    if outcome is None:
        return None
    if not isinstance(outcome, Mapping):
        raise InputError("expected an object", field="outcome")
    for key in outcome:
        if key not in OUTCOME_KEYS:
            raise InputError(f"unknown field; expected {' or '.join(OUTCOME_KEYS)}", field=f"outcome.{key}")
    success, severity = outcome.get("success"), outcome.get("severity")
    if success is not None and not isinstance(success, bool):
        raise InputError(f"expected true or false, got {json_text(success)}", field="outcome.success")
    if severity is not None and severity not in SEVERITIES:
        raise InputError(f"expected one of {', '.join(SEVERITIES)}, got {json_text(severity)}", field="outcome.severity")
    if success:
        raise InputError("true — diagnosis explains failed executions (use check or explain for a successful one)", field="outcome.success")
    return dict(outcome)


def diagnose(
    model: ModelView,
    context: Mapping[str, Any],
    parameters: Mapping[str, Any],
    *,
    outcome: Mapping[str, Any] | None = None,
    seed: int = 0,
    repetitions: int = 20,
    confidence: float = 0.5,
    draws: int = 16,
    growth: float = 1.5,
    max_rounds: int = MAX_ROUNDS,
) -> Diagnosis:
    """Diagnose a failed execution of ``parameters`` in ``context`` and propose a correction.

    The falsification search is bounded by counts (``max_rounds`` spreads of ``repetitions`` x
    ``draws`` perturbations per parameter), never by a clock, so the same input and ``seed``
    give the same diagnosis on any machine; ``Diagnosis.seconds`` reports the time taken.
    """
    if isinstance(max_rounds, bool) or not isinstance(max_rounds, int) or max_rounds < 1:
        raise InputError(f"max_rounds must be a positive integer, got {max_rounds!r}", field="max_rounds")
    outcome = check_outcome(outcome)
    t0 = time.perf_counter()
    spec = model.spec
    ev = model.evaluate(context, parameters)
    ctx, vector, g, mode, verdict = ev.context, ev.vector, ev.grounding, ev.mode, ev.verdict
    rng = np.random.default_rng(check_seed(seed, optional=False))
    if not verdict.accepted and verdict.violated:
        diagnoses = _by_violation(model, g.states[0], g.mode)
        method = "violation"
    else:
        diagnoses = _by_falsification(model, ctx, vector, g.mode, rng, repetitions, confidence, draws, growth, max_rounds)
        method = "falsification"
    correction = _correct(model, ctx, vector, g, mode, diagnoses, rng)
    outside = [] if correction is None else outside_model_data(model, ctx, [correction.parameters[n] for n in spec.parameter_names])
    text = _text(spec, method, mode, verdict, diagnoses, correction, outcome, outside)
    refusals = bounds_reasons(spec, vector)
    if not finite_predict(model.success_model, g.features)[2][0]:
        refusals.append(nonfinite_reason(spec, g.features[0]))
    S, risk = getattr(model, "severity_model", None), None
    if S is not None and not refusals:
        risk = float(severe_risk(S, g.features)[0])
        near = severe_neighbours(S, g.features[0])
        if risk > DEFAULT_MAX_SEVERE_RISK:
            text += f"\nThe severity model foresaw it: {risk_reason(risk, DEFAULT_MAX_SEVERE_RISK, near)}; guided would not execute these parameters."
        else:
            text += f"\nThe severity model predicted severe risk {risk:.2f} here (within max_severe_risk {DEFAULT_MAX_SEVERE_RISK:g})."
    if refusals:
        text += "\nThe executed parameters are outside the spec: " + "; ".join(refusals) + "."
    return Diagnosis(method, mode, tuple(diagnoses), correction, text, time.perf_counter() - t0, risk, tuple(refusals))


def _drivers(spec: Any, relations: list[str]) -> tuple[str, ...]:
    out: list[str] = []
    for r in relations:
        for p in spec.relations[spec.relation_index(r)].parameters:
            if p not in out:
                out.append(p)
    return tuple(out)


def _by_violation(model: ModelView, state: np.ndarray, mode: int) -> list[Cause]:
    spec = model.spec
    repairs = model.repairer().repairs(state, mode)
    out = []
    for rep in repairs:
        params = _drivers(spec, [r for r, _ in rep])
        words = "; ".join(literal_text(spec, r, v) for r, v in rep)
        out.append(
            Cause(
                rep,
                1.0 / len(repairs),
                params[0] if params else None,
                params,
                f"should have held: {words}" + (f" (driven by {', '.join(params)})" if params else " (set by the context)"),
            )
        )
    return out


def _by_falsification(
    model: ModelView,
    ctx: dict[str, np.ndarray],
    vector: np.ndarray,
    mode: int,
    rng: np.random.Generator,
    repetitions: int,
    confidence: float,
    draws: int,
    growth: float,
    max_rounds: int,
) -> list[Cause]:
    spec = model.spec
    p = vector.size
    ranges = np.asarray([q.high - q.low for q in spec.parameters])
    spread = 0.005 * ranges
    # found[r, j]: (violated literals, signed delta) of repetition r, parameter j, at the first failing spread
    found: dict[tuple[int, int], tuple[tuple[Condition, ...], float]] = {}
    checker = model.checker()
    for _ in range(max_rounds):
        if not (spread <= ranges).any() or len(found) >= repetitions * p:
            break
        noise = rng.standard_normal((repetitions, p, draws)) * spread[None, :, None]
        rows = np.repeat(vector[None, None, None, :], repetitions, axis=0).repeat(p, axis=1).repeat(draws, axis=2)
        idx = np.arange(p)
        rows[:, idx, :, idx] += noise.transpose(1, 0, 2)  # perturb parameter j only in block j
        flat = rows.reshape(-1, p)
        states = ground(spec, environment(spec, ctx, flat))
        bv = checker.check(states, np.full(flat.shape[0], mode, dtype=spec.code_dtype))
        rejected = ~bv.accepted.reshape(repetitions, p, draws)
        delta = noise
        for r, j in zip(*np.nonzero(rejected.any(axis=2))):
            if (r, j) in found:
                continue
            cand = np.flatnonzero(rejected[r, j])
            best = cand[np.argmin(np.abs(delta[r, j, cand]))]
            v = bv.verdict((r * p + j) * draws + best)
            found[(int(r), int(j))] = (tuple(x.condition for x in v.violated), float(delta[r, j, best]))
        spread = spread * growth
    counts: Counter[tuple[Condition, int, float]] = Counter()
    for (_, j), (literals, d) in found.items():
        for lit in literals:
            counts[(lit, j, float(np.sign(d)))] += 1
    out = []
    for (lit, j, sign), n in counts.most_common():
        conf = n / repetitions
        if conf <= confidence:
            continue
        rel, value = lit
        pname = spec.parameter_names[j]
        change = "increasing" if sign > 0 else "decreasing"
        out.append(
            Cause(
                (lit,),
                conf,
                pname,
                (pname,),
                f"{literal_text(spec, rel, value)} was close to failing: {change} {pname} breaks it "
                f"(seen in {n} of {repetitions} repetitions)",
                sign,
            )
        )
    return out


def _correct(
    model: ModelView,
    ctx: dict[str, np.ndarray],
    vector: np.ndarray,
    g: Any,
    mode: str,
    diagnoses: list[Cause],
    rng: np.random.Generator,
    n: int = 256,
) -> Correction | None:
    """Move the diagnosed parameters away from the failure; keep clingo-accepted, highest F."""
    spec = model.spec
    names = {p for d in diagnoses for p in d.parameters}
    if not names:
        return None
    idx = [spec.parameter_names.index(p) for p in spec.parameter_names if p in names]
    regions, impossible, _ = parameter_regions(model, g, vector, mode, only=names)
    if impossible:
        return None
    cand = np.repeat(vector[None, :], n, axis=0)
    for pi in idx:
        par = spec.parameters[pi]
        ints = shrink(regions.get(pi, [(par.low, par.high)]), default_margin(par.unit))
        away = [d.direction for d in diagnoses if d.parameter == spec.parameter_names[pi] and d.direction]
        if away:  # falsification: stay on the side away from the literal that nearly broke
            sign = -np.sign(sum(away))
            ints = [(max(lo, vector[pi]), hi) if sign > 0 else (lo, min(hi, vector[pi])) for lo, hi in ints]
            ints = [(lo, hi) for lo, hi in ints if lo <= hi]
        if not ints:
            return None
        widths = np.asarray([hi - lo for lo, hi in ints])
        which = rng.choice(len(ints), size=n, p=widths / widths.sum() if widths.sum() > 0 else None)
        lo = np.asarray([ints[w][0] for w in which])
        hi = np.asarray([ints[w][1] for w in which])
        cand[:, pi] = lo + rng.random(n) * (hi - lo)
    env = environment(spec, ctx, cand)
    bv = model.checker().check(ground(spec, env), np.full(n, g.mode, dtype=spec.code_dtype))
    ok = np.flatnonzero(bv.accepted & ~np.all(cand == vector[None, :], axis=1))
    if ok.size == 0:
        return None
    X = features(spec, env)[ok]
    mean, std, fine = finite_predict(model.success_model, X)
    S = getattr(model, "severity_model", None)
    risk = None if S is None else severe_risk(S, X)
    keep = fine if risk is None else fine & (risk <= DEFAULT_MAX_SEVERE_RISK)  # no correction the severity model calls too risky
    if not keep.any():
        return None
    ok, X, mean, std = ok[keep], X[keep], mean[keep], std[keep]
    risk = None if risk is None else risk[keep]
    move = np.abs(cand[ok] - vector[None, :]).sum(axis=1)
    best = int(np.lexsort((move, -mean.round(6)))[0])
    row = cand[ok[best]]
    changed = {spec.parameter_names[i]: float(row[i] - vector[i]) for i in range(vector.size) if row[i] != vector[i]}
    return Correction(
        {n_: float(v) for n_, v in zip(spec.parameter_names, row)},
        float(mean[best]),
        float(std[best]),
        changed,
        True,
        None if risk is None else float(risk[best]),
    )


def _text(
    spec: Any,
    method: str,
    mode: str,
    verdict: Any,
    diagnoses: list[Cause],
    correction: Correction | None,
    outcome: Mapping[str, Any] | None,
    outside: list[dict[str, Any]] | None = None,
) -> str:
    lines = []
    if outcome and outcome.get("severity"):
        lines.append(f"Outcome: {outcome.get('severity')}.")
    if method == "violation":
        lines.append(
            f"The executed parameters violated {len(verdict.violated)} precondition(s) of mode {mode}: "
            + ", ".join(v.key for v in verdict.violated)
            + "."
        )
        if len(diagnoses) > 1:
            lines.append(f"{len(diagnoses)} minimal repairs are consistent with the domain axioms:")
    elif diagnoses:
        lines.append(
            f"The executed parameters satisfied every precondition of mode {mode}; falsification blames the literals nearest to failing:"
        )
    else:
        lines.append(
            f"The executed parameters satisfied every precondition of mode {mode} and no literal was found near failing; "
            "the failure is outside what the relational model represents."
        )
    lines += [f"- {d.text} (confidence {d.confidence:.2f})" for d in diagnoses]
    if correction is not None:
        change = ", ".join(
            f"{k} {format_change(v, spec.parameters[spec.parameter_names.index(k)].unit)}" for k, v in correction.changed.items()
        )
        doubt = (
            "; F expects it to fail too: sample for parameters R and F both accept"
            if correction.success_mean is not None and correction.success_mean < F_DOUBT
            else ""
        )
        lines.append(
            f"Correction: change {change}; F predicts success {correction.success_mean:.2f} ± {correction.success_std:.2f} "
            f"(accepted by clingo{doubt}{beyond_data_words(outside or [])})."
        )
    else:
        lines.append("No correction found along the diagnosed parameters.")
    return "\n".join(lines)
