"""Sampling, prediction, explanation and diagnosis bodies."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field, model_validator

from execplain.reasoning.diagnose import check_outcome
from execplain.reasoning.sample import MAX_SEED
from execplain.reasoning.samplers import ROBUST_STEP, ROBUST_STEP_BOUNDS, TAU_BOUNDS, Method
from execplain.reasoning.severity import DEFAULT_MAX_SEVERE_RISK

from .common import Context, Parameters, Strict, core_checked
from .explanations import DiagnosisPublic, DriverPublic, ExplanationPublic, Violation

__all__ = [
    "SampleRequest",
    "SamplePublic",
    "RejectedPublic",
    "SampleSummary",
    "SampleResponse",
    "PredictRequest",
    "PredictResponse",
    "ExplainRequest",
    "DiagnoseRequest",
    "Outcome",
    "StoredSample",
    "Violation",
    "SampleWhy",
    "ExplanationPublic",
    "DiagnosisPublic",
]

MAX_SAMPLE_COUNT = 1000
SevereRiskBound = Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)]


class SampleRequest(Strict):
    context: Context
    count: Annotated[int, Field(ge=1, le=MAX_SAMPLE_COUNT)] = 1
    method: Method | None = Field(
        None,
        description="guided (default: clingo-verified and F >= tau at the sample itself, best of a group), "
        "r_plus (the paper's Algorithm 2) or r_minus (Algorithm 2 without verification)",
    )
    tau: Annotated[
        float,
        Field(
            ge=TAU_BOUNDS[0],
            le=TAU_BOUNDS[1],
            allow_inf_nan=False,
            description="minimum predicted success of x_hat and, for guided, of the sample",
        ),
    ] = 0.5
    verify: bool | None = Field(None, description="older spelling: true is r_plus, false r_minus (use method)")
    robust_step: Annotated[float, Field(ge=ROBUST_STEP_BOUNDS[0], le=ROBUST_STEP_BOUNDS[1], allow_inf_nan=False)] | None = Field(
        None,
        description="guided only: rank candidates by F's worst mean within this many length scales along each parameter "
        f"(default {ROBUST_STEP:g}; 0: F at the candidate alone)",
    )
    within_data: bool | None = Field(
        None,
        description="guided only: reject candidates outside the range of F's training data "
        "(default true; false with robust_step 0 is the first guided)",
    )
    max_severe_risk: SevereRiskBound | None = Field(
        None,
        description="refuse candidates whose severe risk under the model's severity model S exceeds this "
        f"(default: guided {DEFAULT_MAX_SEVERE_RISK:g}, r_plus/r_minus none; 1 lets every risk through; no effect without S)",
    )
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] | None = Field(None, description="default: a fresh random seed, returned in the summary")
    include_rejected: bool = Field(
        False,
        description="store the rejected candidates too (up to EXECPLAIN_MAX_STORED_REJECTIONS) and list "
        "them with their ids, which GET /v1/samples/{id}/why answers; otherwise only the "
        "returned samples are stored",
    )
    explain: bool = Field(
        False, description="include each accepted sample's explanation; otherwise null here, and GET /v1/samples/{id}/why gives it"
    )


class SamplePublic(BaseModel):
    id: int
    parameters: dict[str, float]
    mode: str
    success_mean: float | None
    success_std: float | None
    severe_risk: float | None = Field(None, description="the severity model S's predicted severe risk here (null: the model has no S)")
    explanation: ExplanationPublic | None = Field(
        description='why it was accepted (see POST /v1/models/{id}/explain); null unless the request asked "explain": true (and for r_minus)'
    )


class RejectionSuccess(BaseModel):
    """F at a candidate that F rejected (below tau, or outranked within its group)."""

    mean: float
    std: float
    drivers: list[DriverPublic]


class RejectedPublic(BaseModel):
    id: int | None = Field(description="stored sample id (null beyond the storage cap)")
    parameters: dict[str, float]
    reasons: list[str]
    violated: list[Violation]
    success: RejectionSuccess | None = Field(description="F's mean, std and drivers when F rejected the candidate (null otherwise)")


class SampleSummary(BaseModel):
    candidates: int
    rejected: int
    stored_rejected: int = Field(
        description="rejected candidates stored: 0 unless the request asked include_rejected "
        "(at most EXECPLAIN_MAX_STORED_REJECTIONS per request)"
    )
    by_literal: dict[str, int]
    seed: int
    mode: str
    verified: bool
    method: Method
    tau: float | None = Field(None, description="the tau the sampler used")
    robust_step: float | None = Field(
        None, description="guided's ranking step in length scales (0: F at the candidate alone); null for r_plus/r_minus"
    )
    within_data: bool | None = Field(None, description="whether guided kept to the range the robot tried; null for r_plus/r_minus")
    max_severe_risk: float | None = Field(None, description="the severe-risk bound the sampler applied where the model has S (null: none)")


class SampleResponse(BaseModel):
    samples: list[SamplePublic]
    rejected: list[RejectedPublic]
    summary: SampleSummary


class PredictRequest(Strict):
    context: Context
    parameters: Annotated[list[Parameters], Field(min_length=1, max_length=10_000)]


class Prediction(BaseModel):
    parameters: dict[str, float]
    success_mean: float = Field(description="F's mean (F's prior 0 where its value is not a finite number)")
    success_std: float
    severe_risk: float | None = Field(None, description="the severity model S's predicted severe risk (null: the model has no S)")
    accepted: bool = Field(
        True, description="false where the parameters are outside their bounds or F's value is not finite (reasons say which)"
    )
    reasons: list[str] = Field(default_factory=list, description="why the parameters are not admissible (empty when accepted)")


class PredictResponse(BaseModel):
    predictions: list[Prediction]


class ExplainRequest(Strict):
    context: Context
    parameters: Parameters
    tau: Annotated[
        float,
        Field(
            ge=TAU_BOUNDS[0],
            le=TAU_BOUNDS[1],
            allow_inf_nan=False,
            description="the success F must predict for guided sampling to return these parameters",
        ),
    ] = 0.5
    max_severe_risk: SevereRiskBound | None = Field(
        DEFAULT_MAX_SEVERE_RISK,
        description="parameters whose severe risk under the model's severity model S exceeds this are not accepted "
        f"(default guided's {DEFAULT_MAX_SEVERE_RISK:g}; null: no bound; no effect without S)",
    )


class Outcome(Strict):
    """What the teacher saw of the failed execution being diagnosed."""

    success: bool | None = Field(None, description="false, or omitted: diagnosis explains failed executions (true is 422)")
    severity: Literal["none", "failure", "severe"] | None = None

    @model_validator(mode="before")
    @classmethod
    def _checked_by_the_core(cls, data: Any) -> Any:
        """The core's check (reasoning.diagnose.check_outcome): the CLI's words and fields."""

        core_checked(check_outcome, data)
        return data


class DiagnoseRequest(Strict):
    context: Context
    parameters: Parameters
    outcome: Outcome | None = None
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] = 0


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
    tau: float | None = Field(None, description="the tau of the request that drew it (null for rows stored before it was kept)")


class SampleWhy(BaseModel):
    id: int
    accepted: bool
    status: Literal["accepted", "rejected"]
    reasons: list[str]
    explanation: ExplanationPublic
