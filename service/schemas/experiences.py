"""Experience records (the core's JSONL format) in and out."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field, ValidationInfo, field_validator
from pydantic_core import PydanticCustomError

from .common import Context, Name, Parameters, Strict, Timestamp

__all__ = ["ExperienceRecord", "ExperiencesCreate", "ExperienceIds", "ExperiencesPublic"]


class ExperienceRecord(Strict):
    """One experience; context and parameters are checked against the action's spec."""

    action: Name
    object: Name | None = Field(None, description="the object acted on, e.g. drawer_handle (omit for none; a name: letters, digits, _ . -)")
    context: Annotated[
        Context,
        Field(
            description="the context fields of the action, each value a finite number of magnitude at most "
            '1e6, e.g. {"handle_min": [x, y, z], "handle_max": [x, y, z]}'
        ),
    ]
    parameters: Annotated[
        Parameters,
        Field(
            description="one value per action parameter, each within the parameter's bounds [low, high] "
            'in the action\'s spec (GET /v1/actions/{name}), e.g. {"dx": -0.12, "dy": 0.0, "dz": 0.0}'
        ),
    ]
    success: bool
    severity: Literal["none", "failure", "severe"] | None = Field(None, description="default: none for a success, failure otherwise")
    source: Name | None = Field(None, description="where it came from, e.g. robot | sim | human (a name)")
    robot_id: Name | None = Field(None, description="the robot that executed it (a name)")
    seed: int | None = Field(
        None,
        description="the episode's random seed: a signed 64-bit integer, as every integer of a "
        "request body (one beyond [-2**63, 2**63 - 1] is refused with 422: it could "
        "not be read back exactly)",
    )
    model_id: int | str | None = Field(
        None,
        description="the model that proposed the parameters: a stored model's id (it must "
        "exist and be of the action and object), or a name kept elsewhere",
    )
    time: Timestamp | None = None
    id: Any = Field(None, description="ignored: the server assigns ids")
    diagnostics: dict[str, Any] | None = None

    @field_validator("severity")
    @classmethod
    def _severity_matches_success(cls, severity: str | None, info: ValidationInfo) -> str | None:
        """A success has severity none, a failure failure or severe: one contradicting the other is refused."""
        success = info.data.get("success")
        if severity is not None and isinstance(success, bool) and (severity == "none") != success:
            want = "none (or omitted)" if success else "failure or severe (or omitted)"
            raise PydanticCustomError(
                "severity",
                "{got} contradicts success {success}: it must be {want}",
                {"got": repr(severity), "success": str(success).lower(), "want": want},
            )
        return severity


class ExperiencesCreate(Strict):
    experiences: Annotated[list[ExperienceRecord], Field(min_length=1)]


class ExperienceIds(BaseModel):
    ids: list[int]


class ExperiencesPublic(BaseModel):
    experiences: list[dict[str, Any]] = Field(description="records as posted, each with its server-assigned id")
    total: int = Field(description="experiences matching the filters, on every page")
    next_cursor: str | None = Field(
        None,
        description="pass as cursor to get the next page; null on the last page (a page ends "
        "at limit rows or at the server's byte budget, whichever comes first)",
    )
