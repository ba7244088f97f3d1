"""Active acquisition over REST: the next parameters a robot should try, and why."""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from fastapi import APIRouter, Path
from sqlalchemy import select

from execplain.reasoning.acquire import DEFAULT_CRITERION, AcquisitionSettings
from execplain.rules.errors import InputError

from ...schemas.common import ERRORS, MAX_ID, ErrorResponse, PathId
from ...schemas.suggest import SuggestRequest, SuggestResponse
from ...store.tables import ExperienceRow
from .. import operations as ops
from ..deps import ServicesDep

router = APIRouter(prefix="/v1/models/{model_id}", tags=["reasoning"])

ModelId = Annotated[PathId, Path(ge=1, le=MAX_ID, description="model id")]
CONFLICT: dict[int | str, dict[str, Any]] = {
    409: {"model": ErrorResponse, "description": "the context is in a mode the model has not learned"}
}


def severe_labels(services: Any, row: Any, n: int) -> np.ndarray | None:
    """1 where the model's i-th experience was a severe failure; None when the stored
    experiences do not match the model's training points (e.g. a model posted as a document)."""
    ids = list(row.experience_ids or [])
    if len(ids) != n:
        return None
    with services.db.session() as session:
        found = dict(session.execute(select(ExperienceRow.id, ExperienceRow.severity).where(ExperienceRow.id.in_(ids))).all())
    if len(found) != len(set(ids)):
        return None
    return np.asarray([found[i] == "severe" for i in ids], dtype=float)


def _suggest(services: Any, model_id: int, body: SuggestRequest) -> dict[str, Any]:
    from execplain.reasoning.suggest import suggest_parameters  # deferred: the server starts without it

    row, model = ops.model_entry(services, model_id)
    severe = severe_labels(services, row, int(model.success_model.X.shape[0]))
    # the model's own F (no length-scale cap), so that F's numbers here are those of /predict
    criterion = body.criterion or DEFAULT_CRITERION[model.spec.kind]
    settings = AcquisitionSettings(criterion=criterion, kappa=body.kappa, max_risk=body.max_risk, length_scale_cap=0.0)  # type: ignore[arg-type]

    try:
        result = suggest_parameters(
            model, body.context, count=body.count, severe=severe, settings=settings, seed=body.seed, batch=body.batch
        )
    except InputError as exc:
        if exc.field == "model":  # the model the path names (a sparse F)
            exc.field = "model_id"
        raise
    return {
        "suggestions": [s.to_json() for s in result.suggestions],
        "summary": {
            "candidates": result.candidates,
            "safe_candidates": result.safe_candidates,
            "severe_labels": result.severe_labels,
            "criterion": criterion,
            "max_risk": body.max_risk,
            "seed": body.seed,
            "batch": body.batch,
        },
    }


@router.post("/suggest", response_model=SuggestResponse, responses={**ERRORS, **CONFLICT})
def suggest(model_id: ModelId, body: SuggestRequest, services: ServicesDep) -> dict[str, Any]:
    """The next parameters to execute to learn most (active acquisition: F's optimistic success
    among candidates the severity GP predicts safe), each with why in words and R's verdict."""
    return _suggest(services, model_id, body)
