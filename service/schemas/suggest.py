"""Bodies of POST /v1/models/{id}/suggest: the next parameters to try (active acquisition)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, Field

from .common import Context, Strict

__all__ = ["SuggestRequest", "SuggestionPublic", "SuggestSummary", "SuggestResponse"]


class SuggestRequest(Strict):
    context: Context
    count: Annotated[int, Field(ge=1, le=100, description="how many parameterisations to suggest, best first")] = 1
    criterion: Literal["ucb", "straddle", "std", "alternate", "ei", "staged"] | None = Field(
        None,
        description="ucb: F's mean + kappa std (likely successes F is unsure of); straddle: kappa std - |mean - 1/2| "
        "(F's boundary); std: F's uncertainty; alternate: ucb and straddle in turn by the model's experience count; "
        "ei: expected improvement over F's best mean among the candidates; staged: ucb until F reaches 1/2 among "
        "them, then straddle. "
        "Default: the measured one per action kind (reasoning.acquire.DEFAULT_CRITERION)",
    )
    kappa: Annotated[float, Field(ge=0.0, le=10.0, allow_inf_nan=False, description="weight of F's std")] = 1.0
    max_risk: Annotated[
        float,
        Field(
            ge=0.0, le=1.0, allow_inf_nan=False, description="largest upper confidence bound (mean + std) of severe-failure risk allowed"
        ),
    ] = 0.25
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0
    batch: Literal["believer", "top"] = Field(
        "believer",
        description="count > 1: believer, greedy by the criterion with F conditioned on fantasised outcomes (F's "
        "mean) at the earlier picks, so the suggestions spread out; top: the count best by the criterion alone",
    )


class SuggestionPublic(BaseModel):
    parameters: dict[str, float]
    mode: str
    success_mean: float
    success_std: float
    severe_risk: float = Field(description="the severity GP's predicted probability of a severe failure")
    severe_risk_std: float
    safe: bool = Field(description="severe_risk + severe_risk_std <= max_risk")
    accepted: bool | None = Field(description="R's verdict (clingo); null when R has not learned the context's mode")
    violated: list[str]
    reason: str = Field(description="why these parameters, in words")


class SuggestSummary(BaseModel):
    candidates: int
    safe_candidates: int
    severe_labels: int = Field(description="severe failures among the model's experiences (what safety is learned from)")
    criterion: Literal["ucb", "straddle", "std", "alternate", "ei", "staged"]
    max_risk: float
    seed: int
    batch: Literal["believer", "top"]


class SuggestResponse(BaseModel):
    suggestions: list[SuggestionPublic]
    summary: SuggestSummary
