"""Stored samples: what was returned or rejected, and why."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path

from ...schemas.common import ERRORS, MAX_ID, PathId
from ...schemas.reasoning import SampleWhy, StoredSample
from .. import operations as ops
from ..deps import ServicesDep

router = APIRouter(prefix="/v1/samples", tags=["samples"])

SampleId = Annotated[PathId, Path(ge=1, le=MAX_ID, description="sample id")]


@router.get("/{sample_id}", response_model=StoredSample, responses=ERRORS)
def get_sample(sample_id: SampleId, services: ServicesDep) -> Any:
    """A stored candidate: context, parameters, accepted or not, mode and violated literals."""
    row = ops.get_sample(services, sample_id)
    return {c: getattr(row, c) for c in StoredSample.model_fields}


@router.get("/{sample_id}/why", response_model=SampleWhy, responses=ERRORS)
def why(sample_id: SampleId, services: ServicesDep) -> Any:
    """Why the candidate was accepted or rejected, with the explanation (and counterfactual fix)."""
    return ops.why(services, sample_id)
