"""Object-relative parameters: the spec key, conversions to and from metres, relations across sizes."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.rules.errors import SpecError
from execplain.rules.relations import environment, ground
from execplain.rules.relative import from_metric, is_relative, parameter_scale, relative_experiences, to_metric
from execplain.rules.spec import load_action, spec_from_dict

RELATIVE = load_action("grasp_handle_relative")
METRIC = load_action("grasp_handle")
finite = st.floats(-2.0, 2.0, allow_nan=False)
half = st.floats(0.01, 0.4, allow_nan=False)


def test_the_relative_spec_declares_dy_and_dz_in_half_extents() -> None:
    assert [p.relative_to for p in RELATIVE.parameters] == [None, ("handle_min", "handle_max", 1), ("handle_min", "handle_max", 2)]
    assert is_relative(RELATIVE) and not is_relative(METRIC)
    assert RELATIVE.relation_names == METRIC.relation_names


@pytest.mark.parametrize(
    "relative_to, field",
    [
        ({"min": "handle_min", "max": "nope", "axis": 0}, "parameters[0].relative_to.max"),
        ({"min": "handle_min", "max": "handle_max", "axis": 3}, "parameters[0].relative_to.axis"),
        ({"min": "handle_min", "max": "handle_max", "axis": True}, "parameters[0].relative_to.axis"),
        ({"min": "handle_min", "max": "handle_max"}, "parameters[0].relative_to"),
        ("handle", "parameters[0].relative_to"),
    ],
)
def test_a_bad_relative_to_names_its_field(relative_to: object, field: str) -> None:
    doc = json.loads(json.dumps(METRIC.source))
    doc["parameters"][0]["relative_to"] = relative_to
    with pytest.raises(SpecError) as err:
        spec_from_dict(doc)
    assert err.value.field == field


@settings(max_examples=100, deadline=None)
@given(st.tuples(finite, finite, finite), st.tuples(half, half, half), st.tuples(finite, finite, finite))
def test_metres_and_relative_units_round_trip(
    params: tuple[float, float, float], halves: tuple[float, float, float], centre: tuple[float, float, float]
) -> None:
    c, h = np.array(centre), np.array(halves)
    context = {"handle_min": (c - h).tolist(), "handle_max": (c + h).tolist()}
    rel = dict(zip(("dx", "dy", "dz"), params))
    metric = to_metric(RELATIVE, context, rel)
    assert metric["dx"] == pytest.approx(rel["dx"])
    assert metric["dy"] == pytest.approx(rel["dy"] * h[1]) and metric["dz"] == pytest.approx(rel["dz"] * h[2])
    assert from_metric(RELATIVE, context, metric) == pytest.approx(rel)


@settings(max_examples=100, deadline=None)
@given(st.tuples(finite, finite, finite), st.tuples(half, half, half), st.floats(0.3, 3.0))
def test_box_relations_do_not_change_when_the_handle_grows_along_its_bar(
    params: tuple[float, float, float], halves: tuple[float, float, float], factor: float
) -> None:
    """The same relative grasp on a longer bar keeps its side relations (in front/behind/beside/above/below)."""

    def states(h: np.ndarray) -> np.ndarray:
        ctx = {"handle_min": (-h)[None, :], "handle_max": h[None, :]}
        return ground(RELATIVE, environment(RELATIVE, ctx, np.array([params])))[0]

    h = np.array(halves)
    longer = h * np.array([1.0, factor, 1.0])
    side = [RELATIVE.relation_index(r) for r in ("in_front_of_x", "behind_x", "in_front_of_y", "behind_y", "above", "below")]
    assert (states(h)[side] == states(longer)[side]).all()


def test_experiences_in_metres_are_re_expressed_in_relative_units() -> None:
    exp = {
        "action": "grasp_handle",
        "object": "drawer_handle",
        "context": {"handle_min": [0.7, -0.2, 0.5], "handle_max": [0.9, 0.2, 0.6]},
        "parameters": {"dx": -0.12, "dy": 0.1, "dz": -0.025},
        "success": True,
        "severity": "none",
    }
    (rel,) = relative_experiences(RELATIVE, [exp])
    assert rel["action"] == "grasp_handle_relative" and rel["object"] == "drawer_handle"
    assert rel["parameters"] == pytest.approx({"dx": -0.12, "dy": 0.5, "dz": -0.5})
    assert parameter_scale(RELATIVE, {"handle_min": np.array([0.7, -0.2, 0.5]), "handle_max": np.array([0.9, 0.2, 0.6])})[
        0
    ] == pytest.approx([1.0, 0.2, 0.05])
