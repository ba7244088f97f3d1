"""The client's answer types are the service's response models, field by field: the same names,
the same optionality, nested answers of the matching type. A field the server adds or renames
fails here, not in a robot."""

from __future__ import annotations

import dataclasses
import types
import typing
from typing import Any

import pytest
from pydantic import BaseModel

from execplain.client import _types as client
from execplain.service.schemas import experiences, explanations, models, reasoning

# client answer type -> the response model the server validates that answer with
SHAPES: dict[type, type[BaseModel]] = {
    client.Violation: explanations.ViolationAtom,
    client.Quantity: explanations.Quantity,
    client.LiteralExplanation: explanations.LiteralExplanationPublic,
    client.Counterfactual: explanations.CounterfactualPublic,
    client.Driver: explanations.DriverPublic,
    client.SuccessCheck: explanations.SuccessCheckPublic,
    client.OutsideData: explanations.OutsideDataPublic,
    client.Explanation: explanations.ExplanationPublic,
    client.Sample: reasoning.SamplePublic,
    client.RejectionSuccess: reasoning.RejectionSuccess,
    client.Rejected: reasoning.RejectedPublic,
    client.SampleSummary: reasoning.SampleSummary,
    client.SampleResult: reasoning.SampleResponse,
    client.SampleWhy: reasoning.SampleWhy,
    client.Prediction: reasoning.Prediction,
    client.Condition: explanations.ConditionPublic,
    client.Cause: explanations.CausePublic,
    client.Correction: explanations.CorrectionPublic,
    client.Diagnosis: explanations.DiagnosisPublic,
    client.Precondition: models.PreconditionPublic,
    client.Mode: models.ModePublic,
    client.Model: models.ModelPublic,
    client.ExperienceIds: experiences.ExperienceIds,
}
CLIENT_ONLY = {client.Page}  # the client's view of any listing (items, total, next_cursor)
# one client type decodes both server shapes of a violation: with the checker's atom (explanations) and without (rejections)
OPTIONAL_IN_CLIENT = {(client.Violation, "atom")}


def _optional(tp: Any) -> bool:
    return typing.get_origin(tp) in (typing.Union, types.UnionType) and type(None) in typing.get_args(tp)


def _inner(tp: Any) -> Any:
    """The answer type inside Optional / list / tuple / dict, or the type itself."""
    while True:
        args = [a for a in typing.get_args(tp) if a is not type(None) and a is not Ellipsis]
        if not args:
            return tp
        tp = args[-1]


def _fields(cls: type) -> dict[str, Any]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if f.name != "extra"}


def test_every_client_answer_type_has_its_response_model() -> None:
    answers = {getattr(client, n) for n in client.__all__ if dataclasses.is_dataclass(getattr(client, n))}
    assert answers == set(SHAPES) | CLIENT_ONLY


@pytest.mark.parametrize("cls", list(SHAPES), ids=lambda c: c.__name__)
def test_a_client_answer_has_the_response_models_fields_and_optionality(cls: type) -> None:
    schema = SHAPES[cls]
    mine, theirs = _fields(cls), schema.model_fields
    assert sorted(mine) == sorted(theirs), f"{cls.__name__} vs {schema.__name__}"
    for name, tp in mine.items():
        want = _optional(theirs[name].annotation) or (cls, name) in OPTIONAL_IN_CLIENT
        assert _optional(tp) == want, f"{cls.__name__}.{name}: optional {_optional(tp)}, the server's {want}"
        nested = _inner(theirs[name].annotation)
        if isinstance(nested, type) and issubclass(nested, BaseModel):
            assert SHAPES.get(_inner(tp)) in (nested, *nested.__subclasses__()), (
                f"{cls.__name__}.{name}: {_inner(tp)} for {nested.__name__}"
            )
