"""Transfer of a related object's model to an object without one."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter
from pydantic import BaseModel, Field

from ...schemas.common import ERRORS, ErrorResponse, Name, Strict
from ...schemas.models import ModelPublic
from ..deps import ServicesDep, WriteAccess
from ..operations.transfer import transfer

router = APIRouter(prefix="/v1/models", tags=["models"])


class TransferCreate(Strict):
    action: Name
    object: Name = Field(description="the new object, e.g. oven_handle (ontology class OvenHandle or an rdfs:label)")
    min_similarity: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 0.5
    min_own: Annotated[
        int, Field(ge=1, le=1_000_000, description="own experiences after which the object's own model replaces the transfer")
    ] = 50


class TransferPublic(BaseModel):
    model: ModelPublic
    transfer: dict[str, Any] = Field(
        description="provenance: target, source (object, model id, version), similarity, every candidate's Beta posterior, suitability and score"
    )
    explanation: str
    replaces_transfer: bool = Field(
        description="true when the object's own model, learned from its experiences, replaces a transferred one"
    )


@router.post(
    "/transfer",
    response_model=TransferPublic,
    status_code=201,
    dependencies=[WriteAccess],
    responses={**ERRORS, 409: {"model": ErrorResponse, "description": "no related object has a model of the action"}},
)
def transfer_model(body: TransferCreate, services: ServicesDep) -> Any:
    """A model version for an object never seen: the related object's model (ontology, Wu-Palmer,
    Beta-tracked suitability), or the object's own once it has enough experiences."""
    return transfer(services, body.action, body.object, body.min_similarity, body.min_own)
