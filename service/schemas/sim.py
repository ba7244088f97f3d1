"""Simulation: one episode, experiments as background jobs."""

from __future__ import annotations

from datetime import datetime
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import BaseModel, Field

from execplain.sim.protocol import ACQUISITIONS
from execplain.sim.scenarios import DEFAULT_WORLD, SCENARIO_NAMES, WORLD_NAMES

from .common import Id, Parameters, Strict

__all__ = [
    "ExecuteRequest",
    "ExecuteResponse",
    "ExperimentRequest",
    "JobCreated",
    "JobPublic",
    "Scenario",
    "ScenarioPublic",
    "Acquisition",
    "World",
    "WorldPublic",
]

if TYPE_CHECKING:
    Scenario = str
    World = str
    Acquisition = str
else:  # the enums of the OpenAPI schema are the registry's names (sim.scenarios)
    Scenario = Literal[SCENARIO_NAMES]
    World = Literal[WORLD_NAMES]
    Acquisition = Literal[ACQUISITIONS]
WORLD_FIELD = Field(DEFAULT_WORLD, description="the simulated world (sim.scenarios.WORLDS): how scenes are perceived and executed")


class ExecuteRequest(Strict):
    scenario: Scenario
    world: World | None = Field(
        None,
        description="the simulated world (sim.scenarios.WORLDS); default: the world model_id's experiences came from "
        "(its metadata's `world`), else the default world",
    )
    parameters: Parameters | None = Field(None, description="default: sampled from model_id, else the training sampler")
    model_id: Id | None = None
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0
    record: bool = Field(False, description="store the experience and return its id")
    snapshot: bool = Field(False, description="return a PNG of the final scene, base64")


class ExecuteResponse(BaseModel):
    success: bool
    severity: str
    experience: dict[str, Any]
    experience_id: int | None = None
    sample_id: int | None = Field(None, description="the stored sample, when parameters came from the model")
    snapshot_png_base64: str | None = None
    diagnostics: dict[str, Any] = Field(default_factory=dict)
    world: str = Field(DEFAULT_WORLD, description="the world the episode ran in")
    model_world: str | None = Field(None, description="the world model_id's experiences came from, where the model records one")
    note: str | None = Field(None, description="set when the model was learned in another world than the episode's")


class ExperimentRequest(Strict):
    scenario: Scenario
    world: World = WORLD_FIELD
    n_train: Annotated[int, Field(ge=1, le=500)] = 50
    n_eval: Annotated[int, Field(ge=0, le=500)] = 50
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0
    record: bool = Field(False, description="store the training experiences and the learned model")
    acquisition: Acquisition = Field(
        "random",
        description="how the training executions are chosen: random (the paper's Algorithm 1) or active "
        "(safe active acquisition, sim/active.py; the README's 'Fewer teacher episodes')",
    )


class ScenarioPublic(BaseModel):
    """One scenario of the registry: what a simulated episode of it does."""

    name: Scenario
    action: str
    object: str
    paper: bool = Field(description="one of the paper's three scenarios")
    sources: list[str] = Field(description="the scenarios whose models a transfer to this one starts from")
    description: str


class WorldPublic(BaseModel):
    """One simulated world of the registry: how its scenes are built, perceived and executed."""

    name: World
    description: str
    actions: list[str] = Field(description="the actions it executes")
    default: bool = Field(description="the world a request without `world` runs in")


class JobCreated(BaseModel):
    job_id: str


class JobPublic(BaseModel):
    id: str
    kind: str
    status: Literal["queued", "running", "succeeded", "failed", "cancelled"]
    progress: float
    request: dict[str, Any]
    result: dict[str, Any] | None
    error: str | None
    created_at: datetime
    updated_at: datetime
