"""Using a model: sample (Algorithm 2), predict (F), explain, diagnose.

Small requests (a few samples, one explanation, a few predictions: sub-millisecond work) run on
the event loop, which saves the thread hop and GIL hand-offs under load; large ones and
diagnosis (a falsification search of up to a second) run in the threadpool. Samples are stored
through the group-commit writer; the loop never waits on the database lock.
"""
from __future__ import annotations

import asyncio
from typing import Annotated, Any

from fastapi import APIRouter, Path, Request
from starlette.concurrency import run_in_threadpool

from ...schemas import DiagnoseRequest, ExplainRequest, PredictRequest, PredictResponse, SampleRequest, SampleResponse
from ...schemas.common import ERRORS, MAX_ID, ErrorResponse
from .. import operations as ops
from ..deps import ServicesDep, guards_writes_inline, require_write_key
from ..idempotency import IDEMPOTENT, idempotency_key
from ..responses import OrjsonResponse

router = APIRouter(prefix="/v1/models/{model_id}", tags=["reasoning"])

ModelId = Annotated[int, Path(ge=1, le=MAX_ID, description="model id")]
CONFLICT = {409: {"model": ErrorResponse, "description": "the context is in a mode the model has not learned, or sampling failed (detail.by_literal)"}}
INLINE_SAMPLES = 16
INLINE_PREDICTIONS = 256


async def _run(inline: bool, fn: Any, *args: Any) -> Any:
    return fn(*args) if inline else await run_in_threadpool(fn, *args)


@router.post("/sample", response_model=SampleResponse, openapi_extra=IDEMPOTENT, responses={**ERRORS, **CONFLICT})
@guards_writes_inline
async def sample(model_id: ModelId, body: SampleRequest, request: Request) -> Any:
    """Sample execution parameters by Algorithm 2; every candidate is stored (see /v1/samples/{id}/why).
    The response waits for the accepted samples' commit (and the rejected ones' when it lists them,
    or with an Idempotency-Key, whose answer is stored in the same transaction)."""
    await require_write_key(request)
    services, idem = request.app.state.services, await idempotency_key(request)
    drawn = await _run(body.count <= INLINE_SAMPLES and services.models.cached(model_id), ops.draw, services, model_id, body)
    return OrjsonResponse(await asyncio.wrap_future(ops.store_drawn(services, drawn, idem)))


def _predict(services: Any, model_id: int, body: PredictRequest) -> dict[str, Any]:
    _, model = ops.model_entry(services, model_id)
    mean, std = model.predict(body.context, body.parameters)
    return {"predictions": [{"parameters": p, "success_mean": float(m), "success_std": float(s)}
                            for p, m, s in zip(body.parameters, mean.tolist(), std.tolist())]}


@router.post("/predict", response_model=PredictResponse, responses={**ERRORS, **CONFLICT})
async def predict(model_id: ModelId, body: PredictRequest, request: Request) -> Any:
    """F's predicted success (mean and std) for each parameter set in the context."""
    services = request.app.state.services
    inline = len(body.parameters) <= INLINE_PREDICTIONS and services.models.cached(model_id)
    return OrjsonResponse(await _run(inline, _predict, services, model_id, body))


def _explain(services: Any, model_id: int, body: ExplainRequest) -> dict[str, Any]:
    from reasoning.explain import explain as explain_

    _, model = ops.model_entry(services, model_id)
    return explain_(model, body.context, body.parameters).to_json()  # type: ignore[no-any-return]


@router.post("/explain", responses={**ERRORS, **CONFLICT})
async def explain(model_id: ModelId, body: ExplainRequest, request: Request) -> Any:
    """Why the preconditions accept or reject these parameters: literals, margins, counterfactual."""
    services = request.app.state.services
    return OrjsonResponse(await _run(services.models.cached(model_id), _explain, services, model_id, body))


@router.post("/diagnose", responses={**ERRORS, **CONFLICT})
def diagnose(model_id: ModelId, body: DiagnoseRequest, services: ServicesDep) -> dict[str, Any]:
    """Diagnose a failed execution (violated preconditions, or falsification) and suggest a correction."""
    from reasoning.diagnose import diagnose as diagnose_

    _, model = ops.model_entry(services, model_id)
    outcome = body.outcome.model_dump(exclude_none=True) if body.outcome else None
    return diagnose_(model, body.context, body.parameters, outcome=outcome, seed=body.seed).to_json()  # type: ignore[no-any-return]
