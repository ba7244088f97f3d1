"""Simulation: one episode, experiments as background jobs."""
from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field

from .common import Id, Parameters, Strict

__all__ = ["ExecuteRequest", "ExecuteResponse", "ExperimentRequest", "JobCreated", "JobPublic", "Scenario"]

# every scenario of sim.scenes.SCENARIOS (a test keeps them equal), the transfer targets included
Scenario = Literal["drawer_handle", "fridge_handle", "pull_cup", "oven_handle", "cabinet_door_handle", "pull_mug", "pull_bowl"]


class ExecuteRequest(Strict):
    scenario: Scenario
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


class ExperimentRequest(Strict):
    scenario: Scenario
    n_train: Annotated[int, Field(ge=1, le=500)] = 50
    n_eval: Annotated[int, Field(ge=0, le=500)] = 50
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0
    record: bool = Field(False, description="store the training experiences and the learned model")
    acquisition: Literal["random", "active"] = Field(
        "random", description="how the training executions are chosen: random (the paper's Algorithm 1) or active "
                              "(safe active acquisition, sim/active.py; the README's 'Fewer teacher episodes')")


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
