"""Stored experiences stay inside their spec: parameters within [low, high], context values finite
and at most CONTEXT_LIMIT in magnitude, integers too large for a float refused naming the field
(the Python API, the CLI's JSONL files; REST answers the same through the same core check)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.reasoning.model import learn_model
from execplain.rules.errors import ExperienceError, InputError
from execplain.rules.experiences import CONTEXT_LIMIT, parse_context, parse_experiences, parse_parameters, read_experiences
from execplain.rules.spec import load_action
from execplain.service.cli import main
from execplain.sim.protocol import prepare_scene, training_parameters
from execplain.sim.scenarios import SCENARIOS
from tests.conftest import drawer_context
from tests.synthetic import grasp_experiences, pull_experiences

GRASP = load_action("grasp_handle")
PULL = load_action("pull")


def _with_parameter(record: dict, name: str, value: object) -> dict:
    out = copy.deepcopy(record)
    out["parameters"][name] = value
    return out


def test_a_parameter_beyond_its_bounds_is_refused_naming_the_field_and_the_bounds():
    records = grasp_experiences(5, seed=1)
    records[3] = _with_parameter(records[3], "dx", 1e200)
    with pytest.raises(ExperienceError) as info:
        parse_experiences(GRASP, records)
    assert info.value.field == "experiences[3].parameters.dx"
    assert "[-0.4, 0.4]" in info.value.message and "1e+200" in info.value.message


@settings(max_examples=60, deadline=None)
@given(index=st.integers(0, 2), value=st.floats(allow_nan=False, allow_infinity=False))
def test_any_parameter_value_is_stored_exactly_when_inside_its_bounds(index, value):
    q = GRASP.parameters[index]
    record = _with_parameter(grasp_experiences(1, seed=2)[0], q.name, value)
    if q.low <= value <= q.high:
        assert parse_experiences(GRASP, [record]).parameters[0, index] == value
    else:
        with pytest.raises(ExperienceError) as info:
            parse_experiences(GRASP, [record])
        assert info.value.field == f"experiences[0].parameters.{q.name}"


def test_a_pull_duration_beyond_its_bound_is_refused():
    record = _with_parameter(pull_experiences(1, seed=3)[0], "duration", 10.5)
    with pytest.raises(ExperienceError, match=r"duration lies in \[0.0, 10.0\] s") as info:
        parse_experiences(PULL, [record])
    assert info.value.field == "experiences[0].parameters.duration"


@settings(max_examples=40, deadline=None)
@given(digits=st.integers(310, 5000), sign=st.sampled_from([1, -1]), where=st.sampled_from(["dx", "dy", "dz"]))
def test_an_integer_too_large_for_a_float_is_an_error_naming_the_field_not_an_overflow(digits, sign, where):
    value = sign * 10 ** (digits - 1)
    record = _with_parameter(grasp_experiences(1, seed=4)[0], where, value)
    with pytest.raises(ExperienceError, match="does not fit in a float") as info:
        parse_experiences(GRASP, [record])
    assert info.value.field == f"experiences[0].parameters.{where}"
    with pytest.raises(InputError, match="does not fit in a float") as query:  # the verbs' own parsing (explain, predict)
        parse_parameters(GRASP, record["parameters"])
    assert query.value.field == f"parameters.{where}"


def test_a_context_value_too_large_for_a_float_or_beyond_the_limit_is_refused_naming_it():
    ctx = drawer_context()
    ctx["handle_max"] = [ctx["handle_max"][0], 10**400, ctx["handle_max"][2]]
    with pytest.raises(InputError, match="does not fit in a float") as info:
        parse_context(GRASP, ctx)
    assert info.value.field == "context.handle_max[1]"
    ctx["handle_max"][1] = CONTEXT_LIMIT * 10
    with pytest.raises(InputError, match="limit of a context value") as info:
        parse_context(GRASP, ctx)
    assert info.value.field == "context.handle_max[1]"
    ctx["handle_min"], ctx["handle_max"] = [-CONTEXT_LIMIT] * 3, [CONTEXT_LIMIT] * 3  # the limit itself is a context
    parse_context(GRASP, ctx)


def test_the_shipped_seed_data_and_the_synthetic_generators_are_inside_the_bounds():
    seed = read_experiences(Path(__file__).parents[2] / "service" / "seed_data" / "experiences.jsonl")
    for spec in (GRASP, PULL):
        mine = [r for r in seed if r["action"] == spec.name]
        assert len(parse_experiences(spec, mine)) == len(mine) > 0
    for s in range(5):
        parse_experiences(GRASP, grasp_experiences(300, seed=s))
        parse_experiences(PULL, pull_experiences(300, seed=s))


def test_the_simulators_training_parameters_are_inside_the_bounds():
    for scenario, entry in SCENARIOS.items():
        spec = load_action(entry.action)
        records = []
        for i in range(200):
            _, ctx = prepare_scene(scenario, 1, "train", i, world="floating")
            records.append(
                {
                    "action": spec.name,
                    "context": ctx,
                    "success": True,
                    "parameters": training_parameters(scenario, ctx, np.random.default_rng(i)),
                }
            )
        assert len(parse_experiences(spec, records)) == 200, scenario


def test_learning_from_a_file_with_a_parameter_out_of_bounds_names_the_line_and_field(tmp_path, capsys):
    records = grasp_experiences(20, seed=5)
    records[7]["parameters"]["dz"] = -3.0
    path = tmp_path / "e.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    assert main(["learn", str(path), "--action", "grasp_handle", "--out", str(tmp_path / "m.json")]) == 2
    err = capsys.readouterr().err
    assert f"{path}:8: parameters.dz" in err and "[-0.4, 0.4]" in err
    assert not (tmp_path / "m.json").exists()


def test_learning_from_a_file_with_a_huge_integer_names_the_line_and_field(tmp_path, capsys):
    records = grasp_experiences(10, seed=6)
    records[2]["parameters"]["dx"] = "BIG"
    path = tmp_path / "e.jsonl"
    path.write_text("".join(json.dumps(r).replace('"BIG"', "1" + "0" * 330) + "\n" for r in records))
    assert main(["learn", str(path), "--action", "grasp_handle", "--out", str(tmp_path / "m.json")]) == 2
    err = capsys.readouterr().err
    assert f"{path}:3: parameters.dx" in err and "does not fit in a float" in err


def test_the_python_api_refuses_out_of_bounds_experiences_when_learning():
    records = grasp_experiences(30, seed=7)
    records[0]["parameters"]["dx"] = 1e200
    with pytest.raises(ExperienceError) as info:
        learn_model(GRASP, records)
    assert info.value.field == "experiences[0].parameters.dx"
