"""Action specs as data: validation errors name the field; grounding follows eq. 8-10."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from execplain.rules.errors import SpecError, UnknownActionError
from execplain.rules.experiences import parse_context
from execplain.rules.relations import environment, ground, ground_mode, quantities
from execplain.rules.spec import list_actions, load_action, spec_from_dict


def test_shipped_actions(grasp_spec, pull_spec):
    assert {"grasp_handle", "pull"} <= set(list_actions())
    assert grasp_spec.kind == "free" and grasp_spec.modes == ("default",) and grasp_spec.constraint_dims == ()
    assert pull_spec.kind == "constrained" and pull_spec.modes == ("short", "long") and pull_spec.constraint_dims == (0, 1, 2, 3)
    assert {r.name for r in grasp_spec.relations} == {
        "in_front_of_x",
        "in_front_of_y",
        "behind_x",
        "behind_y",
        "above",
        "below",
        "centered_x",
        "centered_y",
        "centered_z",
    }
    assert pull_spec.relations[pull_spec.relation_index("duration")].values == ("short", "long")


def test_grasp_relations_follow_equation_8(grasp_spec):
    ctx = parse_context(grasp_spec, {"handle_min": [0.7, -0.15, 0.69], "handle_max": [0.72, 0.15, 0.71]})
    P = np.array([[-0.12, 0.0, 0.0], [0.0, 0.0, 0.04], [0.02, 0.2, -0.03], [0.0, -0.2, 0.0]])
    S = ground(grasp_spec, environment(grasp_spec, ctx, P))
    names = grasp_spec.relation_names
    row = lambda i: {n for n, v in zip(names, S[i]) if v}
    assert row(0) == {"in_front_of_x", "centered_y", "centered_z"}
    assert row(1) == {"above", "centered_x", "centered_y", "centered_z"}
    assert row(2) == {"behind_x", "behind_y", "below", "centered_x", "centered_z"}
    assert row(3) == {"in_front_of_y", "centered_x", "centered_z"}


def test_pull_relations_and_modes_follow_equations_9_and_10(pull_spec):
    for rx, t, mode, dur in [(0.1, 1.0, "short", "short"), (0.16, 1.5, "long", "long"), (0.3, 1.49, "long", "short")]:
        ctx = parse_context(pull_spec, {"object_position": [0.45 + rx, 0, 0.78], "goal_position": [0.45, 0, 0.78], "edge_distance": 0.5})
        env = environment(pull_spec, ctx, np.array([[t]]))
        S = ground(pull_spec, env)[0]
        assert pull_spec.modes[ground_mode(pull_spec, env)[0]] == mode
        j = pull_spec.relation_index("duration")
        assert pull_spec.relations[j].values[S[j]] == dur
        assert S[pull_spec.relation_index("behind_x")] == 1 and S[pull_spec.relation_index("centered_y")] == 1


def test_grounding_is_vectorised_and_equals_row_by_row(grasp_spec):
    rng = np.random.default_rng(0)
    P = rng.uniform(-0.3, 0.3, (500, 3))
    lo, hi = rng.uniform(0, 0.5, (500, 3)), rng.uniform(0.5, 1.0, (500, 3))
    batch = ground(grasp_spec, environment(grasp_spec, {"handle_min": lo, "handle_max": hi}, P))
    for i in range(0, 500, 50):
        one = ground(grasp_spec, environment(grasp_spec, {"handle_min": lo[i : i + 1], "handle_max": hi[i : i + 1]}, P[i : i + 1]))
        assert (one[0] == batch[i]).all()
    assert batch.shape == (500, 9) and batch.dtype == np.int8


def test_quantities_are_in_action_units(grasp_spec):
    ctx = parse_context(grasp_spec, {"handle_min": [0.7, -0.15, 0.69], "handle_max": [0.72, 0.15, 0.71]})
    q = quantities(grasp_spec, environment(grasp_spec, ctx, np.array([[-0.12, 0.0, 0.032]])))[0]
    assert q[grasp_spec.relation_index("in_front_of_x")] == pytest.approx(-0.11)
    assert q[grasp_spec.relation_index("above")] == pytest.approx(0.022)


def test_user_declared_action_from_a_directory(tmp_path, monkeypatch, grasp_spec):
    doc = copy.deepcopy(grasp_spec.to_dict())
    doc["name"] = "poke"
    (tmp_path / "poke.json").write_text(json.dumps(doc))
    monkeypatch.setenv("EXECPLAIN_ACTIONS_PATH", str(tmp_path))
    assert "poke" in list_actions() and load_action("poke").name == "poke"


def test_unknown_action():
    with pytest.raises(UnknownActionError, match="known: .*grasp_handle"):
        load_action("juggle")


@pytest.mark.parametrize(
    "mutate,field",
    [
        (lambda d: d.update(kind="weird"), "kind"),
        (lambda d: d["relations"][0].update(expr="px - nowhere"), "relations[0].expr"),
        (lambda d: d["relations"][0].update(expr="px +* 2"), "relations[0].expr"),
        (lambda d: d["relations"][0].update(expr="__import__('os')"), "relations[0].expr"),
        (lambda d: d["relations"][0].update(name="In-Front"), "relations[0].name"),
        (lambda d: d["relations"][0].update(op="~"), "relations[0].op"),
        (lambda d: d["parameters"][0].update(low=1, high=0), "parameters[0]"),
        (lambda d: d["features"].pop(), "parameters[2]"),  # dz then drives no feature
        (lambda d: d.update(mode={"name": "m", "expr": "dx", "cuts": [0.1], "values": ["a", "b"]}), "mode.expr"),
        (lambda d: d["axioms"].append({"at_most_one": [["nope", True]]}), "axioms[3].at_most_one[0]"),
    ],
)
def test_spec_errors_name_the_field(grasp_spec, mutate, field):
    doc = copy.deepcopy(grasp_spec.to_dict())
    mutate(doc)
    with pytest.raises(SpecError) as err:
        spec_from_dict(doc)
    assert err.value.field == field
