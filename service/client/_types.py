"""The answers of the REST service as frozen dataclasses, field for field the JSON of
:mod:`execplain.service.schemas` (which is what the core's ``to_json`` writes). Decoding is tolerant:
fields a newer server adds are kept in ``extra`` and otherwise ignored, fields an older server
leaves out take their defaults."""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass, field
from typing import Any, TypeVar

__all__ = [
    "Value",
    "Violation",
    "Quantity",
    "LiteralExplanation",
    "Counterfactual",
    "Driver",
    "SuccessCheck",
    "Explanation",
    "Sample",
    "Rejected",
    "SampleSummary",
    "SampleResult",
    "SampleWhy",
    "Prediction",
    "Condition",
    "Cause",
    "Correction",
    "Diagnosis",
    "Precondition",
    "Mode",
    "Model",
    "Page",
    "ExperienceIds",
    "decode",
]

Value = bool | str  # true/false for a boolean relation, the value's name for an ordinal one
T = TypeVar("T")


@dataclass(frozen=True)
class Violation:
    """A precondition that does not hold; ``atom`` is the checker's atom where the server names it."""

    relation: str
    expected: Value
    actual: Value
    atom: str | None = None


@dataclass(frozen=True)
class Quantity:
    name: str
    value: float | None  # None where the quantity is not a finite number (the literal is violated)
    unit: str


@dataclass(frozen=True)
class LiteralExplanation:
    """One precondition of the mode: required and observed value, the quantity behind it and its margin."""

    relation: str
    expected: Value
    actual: Value
    holds: bool
    quantity: Quantity | None
    margin: float
    text: str
    finite: bool = True


@dataclass(frozen=True)
class Counterfactual:
    """The smallest parameter change that makes every literal hold, re-verified by clingo."""

    parameters: dict[str, float]
    verified: bool
    success_mean: float | None
    success_std: float | None
    changed: dict[str, float]


@dataclass(frozen=True)
class Driver:
    parameter: str
    gradient_per_length_scale: float


@dataclass(frozen=True)
class SuccessCheck:
    mean: float
    std: float
    tau: float
    meets_tau: bool
    drivers: tuple[Driver, ...] = ()


@dataclass(frozen=True)
class Explanation:
    """Why clingo accepts or rejects a parameterisation (the service's view of reasoning.Explanation)."""

    accepted: bool
    mode: str
    literals: tuple[LiteralExplanation, ...]
    violated: tuple[Violation, ...]
    counterfactual: Counterfactual | None
    text: str
    success_mean: float | None = None
    success_std: float | None = None
    counterfactual_note: str = ""
    mode_quantity: Quantity | None = None
    success_check: SuccessCheck | None = None
    f_doubts: bool = False
    refusals: tuple[str, ...] = ()  # why not accepted beyond R's literals (bounds, non-finite values, severe risk)
    severe_risk: float | None = None  # the severity model's predicted risk (None: the model has none)
    max_severe_risk: float | None = None
    extra: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class Sample:
    """An accepted sample: its stored id, parameters, mode and F's prediction there."""

    id: int
    parameters: dict[str, float]
    mode: str
    success_mean: float | None
    success_std: float | None
    explanation: Explanation | None = None
    severe_risk: float | None = None  # the severity model's predicted risk (None: the model has none)


@dataclass(frozen=True)
class Rejected:
    id: int | None
    parameters: dict[str, float]
    reasons: tuple[str, ...]
    violated: tuple[Violation, ...]


@dataclass(frozen=True)
class SampleSummary:
    candidates: int
    rejected: int
    seed: int
    mode: str
    method: str
    verified: bool
    by_literal: dict[str, int] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class SampleResult:
    samples: tuple[Sample, ...]
    rejected: tuple[Rejected, ...]
    summary: SampleSummary


@dataclass(frozen=True)
class SampleWhy:
    id: int
    accepted: bool
    reasons: tuple[str, ...]
    explanation: Explanation


@dataclass(frozen=True)
class Prediction:
    parameters: dict[str, float]
    success_mean: float
    success_std: float
    severe_risk: float | None = None
    accepted: bool = True  # False: outside the bounds or not finite (reasons say which)
    reasons: tuple[str, ...] = ()


@dataclass(frozen=True)
class Condition:
    relation: str
    value: Value


@dataclass(frozen=True)
class Cause:
    """A candidate cause of a failure: what should have held, and the parameter to change first."""

    literals: tuple[Condition, ...]
    confidence: float
    parameter: str | None
    text: str
    parameters: tuple[str, ...] = ()


@dataclass(frozen=True)
class Correction:
    parameters: dict[str, float]
    success_mean: float
    success_std: float
    changed: dict[str, float]
    verified: bool
    severe_risk: float | None = None


@dataclass(frozen=True)
class Diagnosis:
    method: str  # violation | falsification
    mode: str
    diagnoses: tuple[Cause, ...]
    correction: Correction | None
    text: str
    seconds: float = 0.0
    severe_risk: float | None = None  # the severity model's risk at the executed parameters
    refusals: tuple[str, ...] = ()


@dataclass(frozen=True)
class Precondition:
    relation: str
    value: Value
    probability: float
    entropy: float
    support: int


@dataclass(frozen=True)
class Mode:
    learned: bool
    n_experiences: int
    n_successes: int
    preconditions: tuple[Precondition, ...]


@dataclass(frozen=True)
class Model:
    """A stored model version (immutable on the server)."""

    id: int
    action: str
    object: str | None
    version: int
    n_experiences: int
    entropy_threshold: float
    modes: dict[str, Mode]
    created_at: str
    experience_ids: tuple[int, ...] | None = None
    metadata: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Page(typing.Generic[T]):
    """One page of a listing; ``next_cursor`` where the server pages by cursor."""

    items: tuple[T, ...]
    total: int | None
    next_cursor: str | None = None


@dataclass(frozen=True)
class ExperienceIds:
    ids: tuple[int, ...]


_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def decode(tp: Any, data: Any) -> Any:
    """``data`` (parsed JSON) as type ``tp``: dataclasses field by field, tuples and dicts
    element by element; unknown keys of a dataclass with an ``extra`` field land there."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if data is None:
            return None
        inner = [a for a in args if a is not type(None)]
        if len(inner) == 1:
            return decode(inner[0], data)
        return data  # a union of scalars (Value): as the JSON gives it
    if origin is tuple:
        return tuple(decode(typing.get_args(tp)[0], x) for x in (data or ()))
    if origin is dict:
        return {k: decode(typing.get_args(tp)[1], v) for k, v in (data or {}).items()}
    if tp is float:
        return float(data) if data is not None else None
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        hints = _hints(tp)
        names = {f.name for f in dataclasses.fields(tp)}
        values = {k: decode(hints[k], v) for k, v in data.items() if k in names and k != "extra"}
        if "extra" in names:
            values["extra"] = {k: v for k, v in data.items() if k not in names}
        return tp(**values)
    return data
