"""Using a model without storage: F's predictions, explanations, diagnoses (each the core's to_json)."""

from __future__ import annotations

from typing import Any

from execplain.reasoning.diagnose import diagnose as diagnose_
from execplain.reasoning.explain import explain as explain_

from ..deps import Services
from .models import model_entry

__all__ = ["predict", "explain", "diagnose"]


def predict(services: Services, model_id: int, body: Any) -> dict[str, Any]:
    """F's mean and std for each parameter set in the context."""
    _, model = model_entry(services, model_id)
    mean, std = model.predict(body.context, body.parameters)
    return {
        "predictions": [
            {"parameters": p, "success_mean": float(m), "success_std": float(s)}
            for p, m, s in zip(body.parameters, mean.tolist(), std.tolist())
        ]
    }


def explain(services: Services, model_id: int, body: Any) -> dict[str, Any]:
    """Why the model's preconditions accept or reject the parameters (reasoning.explain)."""

    _, model = model_entry(services, model_id)
    return explain_(model, body.context, body.parameters, tau=body.tau).to_json()


def diagnose(services: Services, model_id: int, body: Any) -> dict[str, Any]:
    """Diagnose a failed execution and suggest a correction (reasoning.diagnose)."""

    _, model = model_entry(services, model_id)
    outcome = body.outcome.model_dump(exclude_none=True) if body.outcome else None
    return diagnose_(model, body.context, body.parameters, outcome=outcome, seed=body.seed).to_json()
