"""Sampling, prediction, explanation and diagnosis bodies."""
from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field

from .common import Context, Parameters, Strict

__all__ = ["SampleRequest", "SamplePublic", "RejectedPublic", "SampleSummary", "SampleResponse", "PredictRequest",
           "PredictResponse", "ExplainRequest", "DiagnoseRequest", "Outcome", "StoredSample", "Violation"]

MAX_SAMPLE_COUNT = 1000


class SampleRequest(Strict):
    context: Context
    count: Annotated[int, Field(ge=1, le=MAX_SAMPLE_COUNT)] = 1
    tau: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False, description="minimum predicted success of x_hat")] = 0.5
    verify: bool = Field(True, description="check candidates against the preconditions (R+); false is the paper's R-")
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] | None = Field(None, description="default: a fresh random seed, returned in the summary")
    include_rejected: bool = Field(False, description="list the rejected candidates in the response (they are stored either way)")
    explain: bool = Field(False, description="include each accepted sample's explanation; otherwise null here, and GET /v1/samples/{id}/why gives it")


class Violation(BaseModel):
    relation: str
    expected: bool | str
    actual: bool | str


class SamplePublic(BaseModel):
    id: int
    parameters: dict[str, float]
    mode: str
    success_mean: float | None
    success_std: float | None
    explanation: dict[str, Any] | None = Field(description="why it was accepted (see POST /v1/models/{id}/explain); null unless the request asked \"explain\": true")


class RejectedPublic(BaseModel):
    id: int | None = Field(description="stored sample id (null beyond the storage cap)")
    parameters: dict[str, float]
    reasons: list[str]
    violated: list[Violation]


class SampleSummary(BaseModel):
    candidates: int
    rejected: int
    stored_rejected: int = Field(description="rejected candidates stored (at most EXECPLAIN_MAX_STORED_REJECTIONS per request)")
    by_literal: dict[str, int]
    seed: int
    mode: str
    verified: bool


class SampleResponse(BaseModel):
    samples: list[SamplePublic]
    rejected: list[RejectedPublic]
    summary: SampleSummary


class PredictRequest(Strict):
    context: Context
    parameters: Annotated[list[Parameters], Field(min_length=1, max_length=10_000)]


class Prediction(BaseModel):
    parameters: dict[str, float]
    success_mean: float
    success_std: float


class PredictResponse(BaseModel):
    predictions: list[Prediction]


class ExplainRequest(Strict):
    context: Context
    parameters: Parameters


class Outcome(Strict):
    success: bool | None = None
    severity: Literal["none", "failure", "severe"] | None = None


class DiagnoseRequest(Strict):
    context: Context
    parameters: Parameters
    outcome: Outcome | None = None
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0


class StoredSample(BaseModel):
    id: int
    model_id: int
    context: dict[str, Any]
    parameters: dict[str, float]
    accepted: bool
    verified: bool
    mode: str
    success_mean: float | None
    success_std: float | None
    reasons: list[str]
    violated: list[Violation]
    seed: int | None
    candidate: int
    created_at: datetime


class SampleWhy(BaseModel):
    id: int
    accepted: bool
    status: Literal["accepted", "rejected"]
    reasons: list[str]
    explanation: dict[str, Any]
