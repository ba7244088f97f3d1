"""The node's translation between ROS requests and REST (no rclpy needed): the service's body
paths named as the request's own fields, non-finite numbers named where they are, and "the
default" spelled as the messages can."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pytest
from hypothesis import given
from hypothesis import strategies as st

from execplain.rules.errors import InputError
from execplain.service.ros.convert import context_of, deadline_of, optional_number, ros_field


@dataclass
class Entry:
    name: str
    values: list[float]


@dataclass
class Request:
    model: str = "1"
    context: list[Entry] = field(default_factory=list)
    parameters: list[Entry] = field(default_factory=list)
    severity: str = ""
    tau: float = -1.0
    action: str = ""


REQUEST = Request(
    context=[Entry("handle_max", [0.9, 0.2, 0.7]), Entry("handle_min", [0.7, 0.1, 0.5])],
    parameters=[Entry("dy", [0.0]), Entry("dx", [0.1]), Entry("dz", [0.0])],
)


@pytest.mark.parametrize(
    ("rest", "ros"),
    [
        ("model_id", "model"),
        ("context.handle_min", "context[1]"),
        ("context.handle_min[2]", "context[1].values[2]"),
        ("context", "context"),
        ("parameters.dx", "parameters[1]"),
        ("experiences[0].parameters.dz", "parameters[2]"),
        ("experiences[0].action", "action"),
        ("outcome.severity", "severity"),
        ("tau", "tau"),
        ("body", ""),
        (None, ""),
        ("context.unknown_field", "context"),
    ],
)
def test_rest_fields_are_named_as_the_request_calls_them(rest: str | None, ros: str) -> None:
    assert ros_field(rest, REQUEST) == ros


@given(i=st.integers(0, 1), j=st.integers(0, 2), bad=st.sampled_from([math.nan, math.inf, -math.inf]))
def test_a_non_finite_context_value_is_named_where_it_is(i: int, j: int, bad: float) -> None:
    entries = [Entry("a", [0.1, 0.2, 0.3]), Entry("b", [0.1, 0.2, 0.3])]
    entries[i].values[j] = bad
    with pytest.raises(InputError, match="finite") as caught:
        context_of(entries)
    assert caught.value.field == f"context[{i}].values[{j}]"
    assert ros_field(caught.value.field, Request(context=entries)) == caught.value.field


@given(value=st.floats(allow_nan=False, allow_infinity=False))
def test_negative_is_the_default_and_zero_a_value(value: float) -> None:
    assert optional_number(value, "tau") == (None if value < 0 else value)


def test_deadline_zero_is_the_nodes_and_a_negative_one_is_refused() -> None:
    assert deadline_of(0.0, 10.0) == 10.0 and deadline_of(2.5, 10.0) == 2.5
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(InputError) as caught:
            deadline_of(bad, 10.0)
        assert caught.value.field == "deadline_s"


def test_a_non_finite_optional_number_is_refused_naming_it() -> None:
    with pytest.raises(InputError) as caught:
        optional_number(math.nan, "max_severe_risk")
    assert caught.value.field == "max_severe_risk"
