"""Using a model without storage: F's predictions, explanations, diagnoses (each the core's to_json)."""

from __future__ import annotations

from typing import Any

from execplain.reasoning.diagnose import diagnose as diagnose_
from execplain.reasoning.explain import explain as explain_

from ..deps import Services
from .models import model_entry

__all__ = ["predict", "explain", "diagnose"]


def predict(services: Services, model_id: int, body: Any) -> dict[str, Any]:
    """F's mean and std, S's severe risk and admissibility for each parameter set in the context."""
    _, model = model_entry(services, model_id)
    a = model.assess(body.context, body.parameters)
    risk = [None] * len(body.parameters) if a.severe_risk is None else a.severe_risk.tolist()
    return {
        "predictions": [
            {
                "parameters": p,
                "success_mean": float(m),
                "success_std": float(s),
                "severe_risk": r,
                "accepted": not why,
                "reasons": list(why),
            }
            for p, m, s, r, why in zip(body.parameters, a.mean.tolist(), a.std.tolist(), risk, a.reasons)
        ]
    }


def explain(services: Services, model_id: int, body: Any) -> dict[str, Any]:
    """Why the model's preconditions accept or reject the parameters (reasoning.explain)."""

    _, model = model_entry(services, model_id)
    return explain_(model, body.context, body.parameters, tau=body.tau, max_severe_risk=body.max_severe_risk).to_json()


def diagnose(services: Services, model_id: int, body: Any) -> dict[str, Any]:
    """Diagnose a failed execution and suggest a correction (reasoning.diagnose)."""

    _, model = model_entry(services, model_id)
    outcome = body.outcome.model_dump(exclude_none=True) if body.outcome else None
    return diagnose_(model, body.context, body.parameters, outcome=outcome, seed=body.seed).to_json()
