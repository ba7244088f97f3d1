"""Using a model: sample (Algorithm 2), predict (F), explain, diagnose.

Small requests (a few samples, one explanation, a few predictions: sub-millisecond work) run on
the event loop, which saves the thread hop and GIL hand-offs under load; large ones and
diagnosis (a falsification search, bounded by counts) run in the threadpool. Samples are stored
through the group-commit writer; the loop never waits on the database lock.
"""

from __future__ import annotations

import asyncio
from typing import Annotated, Any

from fastapi import APIRouter, Path, Request

from ...schemas import (
    DiagnoseRequest,
    DiagnosisPublic,
    ExplainRequest,
    ExplanationPublic,
    PredictRequest,
    PredictResponse,
    SampleRequest,
    SampleResponse,
)
from ...schemas.common import ERRORS, MAX_ID, ErrorResponse, PathId
from .. import operations as ops
from ..deps import ServicesDep, guards_writes_inline, require_write_key
from ..idempotency import IDEMPOTENT, idempotency_key
from ..inline import InlineBudget
from ..responses import OrjsonResponse

router = APIRouter(prefix="/v1/models/{model_id}", tags=["reasoning"])

ModelId = Annotated[PathId, Path(ge=1, le=MAX_ID, description="model id")]
CONFLICT: dict[int | str, dict[str, Any]] = {
    409: {
        "model": ErrorResponse,
        "description": "the context is in a mode the model has not learned, or sampling failed (detail.by_literal)",
    }
}
INLINE_SAMPLES = 16
INLINE_PREDICTIONS = 256


INLINE = InlineBudget()  # per process: which model's calls are cheap enough for the event loop


@router.post("/sample", response_model=SampleResponse, openapi_extra=IDEMPOTENT, responses={**ERRORS, **CONFLICT})
@guards_writes_inline
async def sample(model_id: ModelId, body: SampleRequest, request: Request) -> Any:
    """Sample execution parameters (guided by default, or the paper's Algorithm 2): one stored row
    per returned sample, and the rejected candidates too when ``include_rejected`` asks for them
    (see /v1/samples/{id}/why). The response waits for their commit (with an Idempotency-Key, in
    the same transaction as the stored answer)."""
    await require_write_key(request)
    services, idem = request.app.state.services, await idempotency_key(request)
    inline = body.count <= INLINE_SAMPLES and services.models.cached(model_id)
    drawn = await INLINE.run(("sample", model_id), inline, ops.draw, services, model_id, body)
    return OrjsonResponse(await asyncio.wrap_future(ops.store_drawn(services, drawn, idem)))


@router.post("/predict", response_model=PredictResponse, responses={**ERRORS, **CONFLICT})
async def predict(model_id: ModelId, body: PredictRequest, request: Request) -> Any:
    """F's predicted success (mean and std) for each parameter set in the context."""
    services = request.app.state.services
    inline = len(body.parameters) <= INLINE_PREDICTIONS and services.models.cached(model_id)
    return OrjsonResponse(await INLINE.run(("predict", model_id), inline, ops.predict, services, model_id, body))


@router.post("/explain", response_model=ExplanationPublic, responses={**ERRORS, **CONFLICT})
async def explain(model_id: ModelId, body: ExplainRequest, request: Request) -> Any:
    """Why the preconditions accept or reject these parameters: literals, margins, counterfactual."""
    services = request.app.state.services
    inline = services.models.cached(model_id)
    return OrjsonResponse(await INLINE.run(("explain", model_id), inline, ops.explain, services, model_id, body))


@router.post("/diagnose", response_model=DiagnosisPublic, responses={**ERRORS, **CONFLICT})
def diagnose(model_id: ModelId, body: DiagnoseRequest, services: ServicesDep) -> Any:
    """Diagnose a failed execution (violated preconditions, or falsification) and suggest a correction."""
    return OrjsonResponse(ops.diagnose(services, model_id, body))
