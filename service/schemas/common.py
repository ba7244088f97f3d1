"""Shared pieces: the error body, finite numbers, context and parameter objects."""

from __future__ import annotations

import re
from collections.abc import Callable
from datetime import datetime
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field
from pydantic_core import PydanticCustomError

from execplain.rules.errors import ExecplainError
from execplain.rules.names import NAME_MAX_CHARS, NAME_PATTERN, check_name

__all__ = [
    "ErrorDetail",
    "ErrorResponse",
    "Health",
    "AuthCheck",
    "Context",
    "Parameters",
    "Finite",
    "Id",
    "MAX_ID",
    "Strict",
    "ERRORS",
    "CORE_ERROR",
    "core_checked",
    "Name",
    "PathId",
    "Timestamp",
    "canonical_id",
    "MAX_TIME_CHARS",
]

CORE_ERROR = "execplain"  # the type of a validation error that carries a core check's field and words

MAX_ID = 2**63 - 1
Id = Annotated[int, Field(ge=1, le=MAX_ID)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
_CANONICAL_ID = re.compile(r"[1-9][0-9]{0,18}")
MAX_TIME_CHARS = 40  # the longest ISO 8601 timestamp: 2026-01-01T00:00:00.000000+00:00 and room for a zone


def canonical_id(value: Any) -> Any:
    """An id from a path as its one spelling: ASCII digits without sign, leading zero, separator
    or space (int() would also read "1_0" as 10, "+1", "01" or " 1" as 1: another spelling of
    another resource, or of the same one under another Idempotency-Key endpoint)."""
    if isinstance(value, str) and not _CANONICAL_ID.fullmatch(value):
        raise PydanticCustomError(
            "canonical_id",
            "must be a positive integer written in digits only (no sign, leading zero, separator or space), got {got}",
            {"got": repr(value[:24])},
        )
    return value


PathId = Annotated[int, BeforeValidator(canonical_id)]


def _timestamp(value: str) -> str:
    if len(value) > MAX_TIME_CHARS or not value.isascii() or not value.isprintable():
        raise PydanticCustomError(
            "timestamp", "must be an ISO 8601 timestamp of at most {n} printable ASCII characters", {"n": MAX_TIME_CHARS}
        )
    try:
        datetime.fromisoformat(value)
    except ValueError:
        raise PydanticCustomError(
            "timestamp", "must be an ISO 8601 timestamp, e.g. 2026-01-01T12:00:00Z, got {got}", {"got": repr(value[:MAX_TIME_CHARS])}
        ) from None
    return value


# when an experience happened, as ISO 8601 (what datetime.fromisoformat reads: dates, times,
# fractions, offsets and Z); anything else would be stored and shown verbatim
Timestamp = Annotated[
    str,
    AfterValidator(_timestamp),
    Field(
        description="ISO 8601, e.g. 2026-01-01T12:00:00Z (at most 40 characters)",
        examples=["2026-01-01T12:00:00Z"],
        json_schema_extra={"maxLength": MAX_TIME_CHARS},
    ),
]
Context = Annotated[
    dict[str, Any],
    Field(
        description='the context fields of the action, e.g. {"handle_min": [x, y, z], "handle_max": [x, y, z]}',
        examples=[{"handle_min": [0.78, -0.12, 0.55], "handle_max": [0.80, 0.12, 0.57]}],
    ),
]
Parameters = Annotated[
    dict[str, Any],
    Field(
        description='one value per action parameter, e.g. {"dx": -0.12, "dy": 0.0, "dz": 0.0}',
        examples=[{"dx": -0.12, "dy": 0.0, "dz": 0.0}],
    ),
]


def _name(value: str) -> str:
    return core_checked(lambda v: check_name(v, ""), value)


# a name by the core's one rule (rules.names), with the core's words; the pattern is for the
# OpenAPI document (and clients that generate from it)
Name = Annotated[
    str, AfterValidator(_name), Field(json_schema_extra={"pattern": NAME_PATTERN, "minLength": 1, "maxLength": NAME_MAX_CHARS})
]


class Strict(BaseModel):
    """Request bodies: unknown keys are errors, numbers are not parsed from strings."""

    model_config = ConfigDict(extra="forbid", strict=True)


def core_checked(check: Callable[[Any], Any], value: Any) -> Any:
    """``check(value)``, a core validator (the one the CLI and the Python API use), with its
    ExecplainError as a validation error that keeps the core's words and field: the error
    handler names ``field`` (written from the validated value's own key, as
    reasoning.diagnose.check_outcome names outcome.*) under the value's parent location."""
    try:
        return check(value)
    except ExecplainError as exc:  # the message goes in as data: braces in it are no format fields
        raise PydanticCustomError(CORE_ERROR, "{message}", {"message": exc.message, "field": exc.field}) from None


class ErrorDetail(BaseModel):
    field: str | None = Field(None, description="JSON path of the offending input, e.g. experiences[3].context.handle_min[1]")
    message: str
    code: str = Field(description="invalid | not_found | conflict | unauthorized | too_large | sampling_failed | ...")
    errors: list[dict[str, Any]] | None = Field(None, description="all validation errors, when there are several")
    by_literal: dict[str, int] | None = Field(None, description="sampling failures: rejections per literal")


class ErrorResponse(BaseModel):
    detail: ErrorDetail


class Health(BaseModel):
    status: str = "ok"
    version: str
    database: str
    models: int
    experiences: int


class AuthCheck(BaseModel):
    status: str = "ok"
    key_required: bool = Field(description="whether this server's writes need the key (false: any key, or none, is accepted)")


ERRORS: dict[int | str, dict[str, Any]] = {
    404: {"model": ErrorResponse, "description": "unknown id"},
    422: {"model": ErrorResponse, "description": "invalid input; detail.field names it"},
}
