"""Model versions: learn requests and the model as the API shows it."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any

from pydantic import BaseModel, Field

from execplain.reasoning.success import NOISE_MIN
from execplain.rules.learn import DEFAULT_ENTROPY_THRESHOLD

from .common import Name, Strict

__all__ = ["ModelCreate", "PreconditionPublic", "ModePublic", "ModelPublic", "ModelsPublic"]


class ModelCreate(Strict):
    action: Name
    object: Name | None = Field(None, description="learn only from experiences of this object (default: all)")
    entropy_threshold: Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False, description="delta of eq. (2)")] = (
        DEFAULT_ENTROPY_THRESHOLD
    )
    noise: Annotated[
        float | None,
        Field(
            ge=NOISE_MIN,
            le=10.0,
            allow_inf_nan=False,
            description="fix F's noise term, at least 1e-10 (scikit-learn's jitter: less cannot "
            "factor the kernel matrix of repeated experiences; default: learned from the data)",
        ),
    ] = None
    seed: Annotated[int | None, Field(ge=0, le=2**32 - 1, description="random state of the GP fit (default 0)")] = None


class PreconditionPublic(BaseModel):
    relation: str
    value: bool | str
    probability: float
    entropy: float
    support: int


class ModePublic(BaseModel):
    learned: bool
    n_experiences: int
    n_successes: int
    preconditions: list[PreconditionPublic]


class ModelPublic(BaseModel):
    id: int
    action: str
    object: str | None
    version: int
    n_experiences: int
    entropy_threshold: float
    modes: dict[str, ModePublic]
    severity_model: bool = Field(
        False, description="whether the model carries a severity model S (learned where some experience failed severely)"
    )
    created_at: datetime
    experience_ids: list[int] | None = Field(None, description="the experiences it was learned from (single-model reads only)")
    metadata: dict[str, Any] = Field(default_factory=dict)


class ModelsPublic(BaseModel):
    models: list[ModelPublic]
    total: int = Field(description="model versions matching the filters, on every page")
    next_cursor: str | None = Field(
        None,
        description="pass as cursor to get the next page; null on the last page (a page ends "
        "at limit rows or at the server's byte budget, whichever comes first)",
    )
