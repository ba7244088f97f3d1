"""Experience records (the core's JSONL format) in and out."""
from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field

from .common import Context, Name, Parameters, Strict

__all__ = ["ExperienceRecord", "ExperiencesCreate", "ExperienceIds", "ExperiencePublic", "ExperiencesPublic"]


class ExperienceRecord(Strict):
    """One experience; context and parameters are checked against the action's spec."""

    action: Name
    object: Name | None = Field(None, description="the object acted on, e.g. drawer_handle (omit for none; a name: letters, digits, _ . -)")
    context: Context
    parameters: Parameters
    success: bool
    severity: Literal["none", "failure", "severe"] | None = Field(None, description="default: none for a success, failure otherwise")
    source: Name | None = Field(None, description="where it came from, e.g. robot | sim | human (a name)")
    robot_id: Name | None = Field(None, description="the robot that executed it (a name)")
    seed: int | None = None
    model_id: int | str | None = Field(None, description="the model that proposed the parameters: a stored model's id (it must "
                                                        "exist and be of the action and object), or a name kept elsewhere")
    time: float | str | None = None
    id: Any = Field(None, description="ignored: the server assigns ids")
    diagnostics: dict[str, Any] | None = None


class ExperiencesCreate(Strict):
    experiences: Annotated[list[ExperienceRecord], Field(min_length=1)]


class ExperienceIds(BaseModel):
    ids: list[int]


class ExperiencesPublic(BaseModel):
    experiences: list[dict[str, Any]] = Field(description="records as posted, each with its server-assigned id")
    total: int = Field(description="experiences matching the filters, on every page")
    next_cursor: str | None = Field(None, description="pass as cursor to get the next page; null on the last page (a page ends "
                                                      "at limit rows or at the server's byte budget, whichever comes first)")
