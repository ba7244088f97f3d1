"""Simulation: one PyBullet episode, or the paper's experiment as a background job."""

from __future__ import annotations

import asyncio
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from fastapi import APIRouter
from starlette.concurrency import run_in_threadpool

from execplain.rules.errors import InputError
from execplain.rules.spec import load_action
from execplain.sim.protocol import prepare_scene
from execplain.sim.scenarios import DEFAULT_WORLD, SCENARIOS, WORLDS
from execplain.sim.scenarios import scenario as get_scenario

from ...limits import LimitReached
from ...schemas import ExecuteRequest, ExecuteResponse, ExperimentRequest, JobCreated, ScenarioPublic, WorldPublic
from ...schemas.common import ERRORS
from ...schemas.reasoning import SampleRequest
from ...store import crud
from .. import operations as ops
from ..deps import Services, ServicesDep, WriteAccess
from ..idempotency import IDEMPOTENT, IdempotencyDep, public
from ..responses import OrjsonResponse

router = APIRouter(prefix="/v1/sim", tags=["simulation"])


def _model_world(model: Any) -> str | None:
    """The registered world a model's metadata names as its experiences' world, if any."""
    world = model.metadata.get("world") if model is not None else None
    return world if isinstance(world, str) and world in WORLDS else None


def _prepare(services: Services, body: ExecuteRequest) -> tuple[dict[str, float] | None, int | None, str, str | None]:
    """The episode's parameters: given (checked against the spec), sampled from the model, or
    None for the training sampler; the stored sample id when sampled; the world it runs in (the
    request's, else the model's own, else the default) and the model's own world."""
    entry = get_scenario(body.scenario)
    action = entry.action
    model = None
    if body.model_id is not None:
        _, model = ops.model_entry(services, body.model_id)
        if model.spec.name != action:
            raise InputError(
                f"model {body.model_id} is for action {model.spec.name!r}; scenario {body.scenario!r} needs {action!r}", field="model_id"
            )
        obj = entry.object
        if body.record and model.object_name is not None and model.object_name != obj:  # checked before the episode runs, not after
            raise InputError(
                f"model {body.model_id} is a model of object {model.object_name!r}; a recorded episode of scenario "
                f"{body.scenario!r} is of object {obj!r} (run it without record to try the model there)",
                field="model_id",
            )
    model_world = _model_world(model)
    world = body.world or model_world or DEFAULT_WORLD
    if body.parameters is not None:
        spec = model.spec if model is not None else load_action(action)
        ops.check_parameters(spec, body.parameters, bounded=True)
        return {k: float(v) for k, v in body.parameters.items()}, None, world, model_world
    if model is None:
        return None, None, world, model_world
    _, context = prepare_scene(body.scenario, body.seed, "eval", 0, world)
    out = ops.sample(services, body.model_id, SampleRequest(context=context, count=1, seed=body.seed))  # type: ignore[arg-type]
    s = out["samples"][0]
    return {k: float(v) for k, v in s["parameters"].items()}, s["id"], world, model_world


@router.get("/scenarios", response_model=list[ScenarioPublic], responses=ERRORS)
def list_scenarios() -> Any:
    """The simulated scenarios (the registry every layer reads): action, object, transfer sources."""
    return [s.to_json() for s in SCENARIOS.values()]


@router.get("/worlds", response_model=list[WorldPublic], responses=ERRORS)
def list_worlds() -> Any:
    """The simulated worlds (the registry's second axis): the floating gripper, the Panda with a camera."""
    return [w.to_json() for w in WORLDS.values()]


@router.post("/execute", response_model=ExecuteResponse, dependencies=[WriteAccess], openapi_extra=IDEMPOTENT, responses=ERRORS)
async def execute(body: ExecuteRequest, services: ServicesDep, idem: IdempotencyDep) -> Any:
    """Run one PyBullet episode (in a worker process) on the scene drawn from the seed, in the
    request's world, else the model's own world (the one its experiences came from), else the default."""
    parameters, sample_id, world, model_world = await run_in_threadpool(_prepare, services, body)
    note = None
    if model_world is not None and world != model_world:
        note = f"model {body.model_id} was learned in the {model_world} world; this episode ran in the {world} world"
    try:
        out = await asyncio.wrap_future(services.jobs.submit_episode(body.scenario, body.seed, parameters, body.snapshot, world))
    except BrokenProcessPool:  # the episode's worker died (not the request's fault): a fresh pool for the retry
        services.jobs.discard_pool()
        raise LimitReached(
            "the simulation worker running this episode stopped; retry the request",
            field=None,
            status=503,
            code="unavailable",
            retry_after_s=1,
        ) from None
    experience = out["experience"]
    if body.model_id is not None and parameters is not None:
        experience["model_id"] = body.model_id

    def answer(experience_id: int | None) -> Any:
        return public(
            ExecuteResponse,
            {
                "success": experience["success"],
                "severity": experience["severity"],
                "experience": experience,
                "experience_id": experience_id,
                "sample_id": sample_id,
                "snapshot_png_base64": out["snapshot_png_base64"],
                "diagnostics": out["diagnostics"],
                "world": world,
                "model_world": model_world,
                "note": note,
            },
        )

    if body.record:  # the answer is stored (with a key) in the experience's transaction
        ids = await run_in_threadpool(ops.store_experiences, services, [experience], idem, lambda ids: (200, answer(ids[0])))
        return OrjsonResponse(answer(ids[0]))
    if idem is not None:
        await run_in_threadpool(ops.remember, services, idem, 200, answer(None))
    return OrjsonResponse(answer(None))


@router.post(
    "/experiments", response_model=JobCreated, status_code=202, dependencies=[WriteAccess], openapi_extra=IDEMPOTENT, responses=ERRORS
)
def start_experiment(body: ExperimentRequest, services: ServicesDep, idem: IdempotencyDep) -> Any:
    """Start the paper's experiment (Algorithm 1, then before / R- / R+) as a job; poll /v1/jobs/{id}."""
    request = body.model_dump()

    def on_done(result: dict[str, Any]) -> dict[str, Any]:
        out = {"summary": result["summary"], "table": result["table"]}
        if body.record:
            with services.db.write() as session:
                ids = crud.add_experiences(session, result["experiences"])
            doc = result["model"]
            row = crud.add_model(services.db, doc["action"], doc.get("object"), doc, ids)
            services.counts.invalidate()
            out.update({"model_id": row.id, "experience_ids": ids})
        return out

    return {"job_id": services.jobs.start_experiment(request, on_done, idem)}
