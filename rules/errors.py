"""The exception hierarchy of execplain: every error a user can cause is an ExecplainError.

Each error carries an optional ``field`` (the JSON path of the offending input) so the CLI can
print one clear line and the REST service can answer 4xx naming the field.
"""

from __future__ import annotations

__all__ = [
    "ExecplainError",
    "SpecError",
    "UnknownActionError",
    "ExperienceError",
    "LearningError",
    "ModelFormatError",
    "InputError",
    "SamplingError",
    "ModeNotLearnedError",
    "ExportError",
]


class ExecplainError(Exception):
    """Base class; ``field`` names the offending input where there is one."""

    def __init__(self, message: str, *, field: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.field = field

    def __str__(self) -> str:
        return f"{self.field}: {self.message}" if self.field else self.message


class SpecError(ExecplainError):
    """An action spec is malformed (unknown names, bad expressions, bad thresholds)."""


class UnknownActionError(ExecplainError):
    """No action spec of that name is registered."""


class ExperienceError(ExecplainError):
    """An experience record is malformed (missing fields, NaN, wrong dimension, bad label)."""


class InputError(ExecplainError):
    """A context or parameter set handed to a model is malformed."""


class LearningError(ExecplainError):
    """Learning is impossible from the given experiences (empty, all failures, a mode without successes)."""


class ModelFormatError(ExecplainError):
    """A model JSON document cannot be read (schema version, missing keys, inconsistent data)."""


class ModeNotLearnedError(ExecplainError):
    """The context falls into a qualitative mode for which no successful experience was seen."""


class SamplingError(ExecplainError):
    """Algorithm 2 found no acceptable sample within its bounded number of rounds; ``field`` is the
    context by default (no sample in that context), or the option that ruled every candidate out."""

    def __init__(
        self, message: str, *, by_literal: dict[str, int] | None = None, candidates: int = 0, field: str | None = "context"
    ) -> None:
        super().__init__(message, field=field)
        self.by_literal = dict(by_literal or {})
        self.candidates = candidates


class ExportError(ExecplainError):
    """A model cannot be written in the requested format (an unwritable name, nothing learned)."""
