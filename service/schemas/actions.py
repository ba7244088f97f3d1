"""Action specs as the API shows them."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field

__all__ = ["ActionPublic", "ActionsPublic", "InvalidAction"]


class ActionPublic(BaseModel):
    name: str
    kind: Literal["free", "constrained"]
    description: str
    origin: Literal["shipped", "user", "registered"] = Field(
        description="shipped with execplain, a user's file in $EXECPLAIN_ACTIONS_PATH, or registered through the API"
    )
    parameters: list[str]
    context: dict[str, int] = Field(description="context field -> number of values")
    modes: list[str]
    spec: dict[str, Any] = Field(description="the declared spec document (schema execplain.action/1)")


class InvalidAction(BaseModel):
    """A spec file in $EXECPLAIN_ACTIONS_PATH that does not load, and why (the rest are listed)."""

    name: str
    field: str | None = Field(description="the file and the entry at fault")
    message: str


class ActionsPublic(BaseModel):
    actions: list[ActionPublic]
    invalid: list[InvalidAction] = Field(
        default_factory=list, description="user spec files that fail validation; using them answers 422 with the same message"
    )
    next_cursor: str | None = Field(
        None,
        description="pass as cursor to get the next page; null on the last page (a page ends "
        "at limit actions or at the server's byte budget)",
    )
