"""Input checks a new user meets first: the diagnosed outcome, context boxes, tau, learn --action
(Python API and CLI; the REST side is tests/service/test_input_checks.py)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.reasoning.diagnose import check_outcome, diagnose
from execplain.reasoning.explain import explain
from execplain.reasoning.model import learn_model
from execplain.reasoning.sample import check_tau, sample_parameters
from execplain.reasoning.samplers import sampler_for
from execplain.reasoning.suggest import suggest_parameters
from execplain.rules.errors import ExperienceError, InputError
from execplain.rules.experiences import SEVERITIES, box_fields, parse_context, parse_experiences, read_experiences
from execplain.rules.spec import spec_from_dict
from execplain.service.cli import main
from tests.conftest import drawer_context
from tests.synthetic import grasp_experiences, pull_experiences

ROOT = Path(__file__).resolve().parents[2]
GOOD = {"dx": -0.12, "dy": 0.0, "dz": 0.0}
SWAPPED = {"handle_min": [0.89, 0.18, 0.69], "handle_max": [0.71, -0.21, 0.58]}  # a box with min and max exchanged


def write_jsonl(path: Path, records: list[dict]) -> str:
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    return str(path)


@pytest.fixture(scope="module")
def model_file(tmp_path_factory, drawer_model) -> str:
    path = tmp_path_factory.mktemp("checks") / "m.json"
    drawer_model.save(path)
    return str(path)


def run(argv: list[str], capsys) -> tuple[int, str]:
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.err.strip()


# 1. the outcome handed to diagnose

OUTCOME_VALUES = st.one_of(st.booleans(), st.none(), st.sampled_from(SEVERITIES + ("bad", "")), st.integers(-1, 2))


@settings(max_examples=200, deadline=None)
@given(outcome=st.dictionaries(st.sampled_from(["success", "severity", "succes", "Severity"]), OUTCOME_VALUES, max_size=3))
def test_an_outcome_is_accepted_exactly_when_it_describes_a_failure(outcome):
    unknown = sorted(set(outcome) - {"success", "severity"})
    success, severity = outcome.get("success"), outcome.get("severity")
    bad_success = success is not None and success is not False
    bad_severity = severity is not None and severity not in SEVERITIES
    if not (unknown or bad_success or bad_severity):
        assert check_outcome(outcome) == outcome
        return
    with pytest.raises(InputError) as err:
        check_outcome(outcome)
    named = (
        {f"outcome.{k}" for k in unknown}
        | ({"outcome.success"} if bad_success else set())
        | ({"outcome.severity"} if bad_severity else set())
    )
    assert err.value.field in named and "\n" not in str(err.value)


def test_diagnose_refuses_a_bad_outcome_in_the_python_api(drawer_model):
    for outcome, field in [
        ({"severity": "bad"}, "outcome.severity"),
        ({"succes": False}, "outcome.succes"),
        ({"success": True}, "outcome.success"),
        ({"success": True, "severity": "none"}, "outcome.success"),
        ({"success": 0}, "outcome.success"),
        (["severe"], "outcome"),
    ]:
        with pytest.raises(InputError) as err:
            diagnose(drawer_model, drawer_context(), GOOD, outcome=outcome)  # type: ignore[arg-type]
        assert err.value.field == field, outcome
    report = diagnose(drawer_model, drawer_context(), GOOD, outcome={"success": False, "severity": "none"})
    assert report.text.startswith("Outcome: none.")


def test_cli_diagnose_names_the_outcome_field(model_file, capsys):
    base = ["diagnose", model_file, "--context", json.dumps(drawer_context()), "--parameters", json.dumps(GOOD), "--outcome"]
    for outcome, line in [
        ('{"severity":"bad"}', 'outcome.severity: expected one of none, failure, severe, got "bad"'),
        ('{"succes":false}', "outcome.succes: unknown field; expected success or severity"),
        ('{"success":true}', "outcome.success: true — diagnosis explains failed executions"),
    ]:
        code, err = run(base + [outcome], capsys)
        assert code == 2 and line in err and len(err.splitlines()) == 1, err
    assert main(base + ['{"success": false, "severity": "severe"}']) == 0
    assert capsys.readouterr().out.startswith("Outcome: severe.")


# 2. context boxes


@settings(max_examples=100, deadline=None)
@given(lo=st.lists(st.floats(-2, 2), min_size=3, max_size=3), hi=st.lists(st.floats(-2, 2), min_size=3, max_size=3))
def test_a_box_is_accepted_exactly_when_min_is_nowhere_above_max(grasp_spec, lo, hi):
    below = [i for i in range(3) if hi[i] < lo[i]]
    if not below:
        ctx = parse_context(grasp_spec, {"handle_min": lo, "handle_max": hi})
        assert (ctx["handle_min"] <= ctx["handle_max"]).all()
        return
    with pytest.raises(InputError) as err:
        parse_context(grasp_spec, {"handle_min": lo, "handle_max": hi})
    i = below[0]
    assert err.value.field == f"context.handle_max[{i}]"
    assert err.value.message == f"{hi[i]!r} is below handle_min[{i}] = {lo[i]!r}"


def test_boxes_are_found_by_name_and_equal_size(grasp_spec, pull_spec):
    doc = json.loads((ROOT / "docs" / "examples" / "place_object" / "place_object.json").read_text())
    doc["context"] += [{"name": "height_min"}, {"name": "height_max"}, {"name": "width_min", "size": 2}, {"name": "width_max", "size": 3}]
    spec = spec_from_dict(doc)
    assert box_fields(spec) == [("region_min", "region_max"), ("height_min", "height_max")]
    assert box_fields(grasp_spec) == [("handle_min", "handle_max")] and box_fields(pull_spec) == []
    ctx = {
        "region_min": [0.0, 0.0],
        "region_max": [1.0, 1.0],
        "height_min": 2.0,
        "height_max": 1.0,
        "width_min": [5, 5],
        "width_max": [0, 0, 0],
    }
    with pytest.raises(InputError) as err:
        parse_context(spec, ctx)
    assert str(err.value) == "context.height_max: 1.0 is below height_min = 2.0"  # a number is named bare, and width is no box
    parse_context(spec, {**ctx, "height_max": 2.0})  # a flat box (min = max) is a box


def test_a_swapped_box_is_refused_by_check_sample_and_explain(drawer_model, model_file, capsys):
    for call in (
        lambda: drawer_model.check(SWAPPED, GOOD),
        lambda: sample_parameters(drawer_model, SWAPPED),
        lambda: explain(drawer_model, SWAPPED, GOOD),
        lambda: diagnose(drawer_model, SWAPPED, GOOD),
    ):
        with pytest.raises(InputError, match=r"^context.handle_max\[0\]: 0.71 is below handle_min\[0\] = 0.89$"):
            call()
    code, err = run(["check", model_file, "--context", json.dumps(SWAPPED), "--parameters", json.dumps(GOOD)], capsys)
    assert code == 2 and err == "execplain: error: context.handle_max[0]: 0.71 is below handle_min[0] = 0.89"


def test_learn_names_the_line_of_a_swapped_box(tmp_path, capsys):
    records = grasp_experiences(5, seed=3)
    lo, hi = records[3]["context"]["handle_min"], records[3]["context"]["handle_max"]
    records[3]["context"] = {"handle_min": [lo[0], hi[1] + 0.05, lo[2]], "handle_max": hi}
    path = tmp_path / "e.jsonl"
    path.write_text("\n" + "".join(json.dumps(r) + "\n" for r in records))  # a blank first line: the record is on line 5
    code, err = run(["learn", str(path), "--action", "grasp_handle", "--out", str(tmp_path / "m.json")], capsys)
    assert code == 2 and err.startswith(f"execplain: error: {path}:5: context.handle_max[1]: ") and len(err.splitlines()) == 1, err


def test_shipped_experiences_and_generated_ones_are_proper_boxes(grasp_spec):
    seed = [r for r in read_experiences(ROOT / "service" / "seed_data" / "experiences.jsonl") if r["action"] == "grasp_handle"]
    assert len(parse_experiences(grasp_spec, seed)) == len(seed) > 0
    generated = grasp_experiences(200, seed=5) + grasp_experiences(200, vertical=True, seed=6)
    assert len(parse_experiences(grasp_spec, generated)) == 400


# 3. tau


@settings(max_examples=60, deadline=None)
@given(tau=st.one_of(st.floats(allow_nan=True), st.integers(-3, 3), st.booleans()))
def test_tau_is_a_number_within_0_and_1(tau):
    if not isinstance(tau, bool) and 0.0 <= tau <= 1.0:
        assert check_tau(tau) == float(tau)
        return
    with pytest.raises(InputError) as err:
        check_tau(tau)
    assert err.value.field == "tau"


@pytest.mark.parametrize("tau", [1.5, -1.0, math.nan, math.inf])
def test_sample_and_explain_refuse_tau_outside_0_1(drawer_model, tau):
    for call in (
        lambda: sample_parameters(drawer_model, drawer_context(), sampler_for(tau=tau)),
        lambda: explain(drawer_model, drawer_context(), GOOD, tau=tau),
    ):
        with pytest.raises(InputError) as err:
            call()
        assert err.value.field == "tau" and "[0, 1]" in err.value.message


def test_cli_sample_and_explain_name_the_tau_flag(model_file, capsys):
    ctx = json.dumps(drawer_context())
    for argv in (
        ["sample", model_file, "--context", ctx, "--tau", "1.5"],
        ["sample", model_file, "--context", ctx, "--tau=-1"],
        ["explain", model_file, "--context", ctx, "--parameters", json.dumps(GOOD), "--tau", "7"],
    ):
        code, err = run(argv, capsys)
        assert code == 2 and err.startswith("execplain: error: --tau: must be a number within [0, 1]") and len(err.splitlines()) == 1, err
    code, err = run(["sample", model_file, "--context", ctx, "--count", "0"], capsys)
    assert code == 2 and err.startswith("execplain: error: --count: "), err
    assert main(["sample", model_file, "--context", ctx, "--tau", "1", "--seed", "1"]) == 0  # the bound itself is a tau


# 4. learn --action on a file of several actions


def test_learn_action_keeps_the_files_records_of_that_action(tmp_path, capsys):
    path = write_jsonl(
        tmp_path / "mixed.jsonl",
        grasp_experiences(40, seed=7) + pull_experiences(60, seed=8) + grasp_experiences(20, vertical=True, seed=9),
    )
    out = tmp_path / "m.json"
    assert main(["learn", path, "--action", "pull", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["n_experiences"] == 60
    assert main(["learn", path, "--action", "grasp_handle", "--object", "fridge_handle", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["n_experiences"] == 20
    capsys.readouterr()
    code, err = run(["learn", path, "--action", "grasp_handle_relative", "--out", str(out)], capsys)
    assert code == 2 and err == f"execplain: error: --action: no experience of action 'grasp_handle_relative' in {path}"


def test_learn_action_still_names_a_record_without_an_action(tmp_path, capsys):
    records = pull_experiences(4, seed=8)
    del records[2]["action"]
    path = write_jsonl(tmp_path / "p.jsonl", records)
    code, err = run(["learn", path, "--action", "pull", "--out", str(tmp_path / "m.json")], capsys)
    assert code == 2 and err == f"execplain: error: {path}:3: action: missing field", err


def test_learn_help_says_action_filters(capsys):
    with pytest.raises(SystemExit):
        main(["learn", "--help"])
    assert "learn only from the file's experiences of this action" in " ".join(capsys.readouterr().out.split())


NUMPY_FLOATS = st.sampled_from([float, __import__("numpy").float64, __import__("numpy").float32])


@settings(max_examples=40, deadline=None)
@given(
    box=st.lists(st.floats(-1.0, 1.0, allow_nan=False, width=32), min_size=6, max_size=6),
    offset=st.lists(st.floats(-0.25, 0.25, allow_nan=False, width=32), min_size=3, max_size=3),
    kind=NUMPY_FLOATS,
)
def test_numpy_arrays_and_scalars_mean_what_the_lists_mean(drawer_model, box, offset, kind):
    """Python callers hand in numpy: a context of arrays and parameters of numpy scalars give the
    same explanation as the same numbers as JSON lists and floats."""

    lo, hi = np.minimum(box[:3], box[3:]), np.maximum(box[:3], box[3:])
    as_lists = {"handle_min": [float(v) for v in lo], "handle_max": [float(v) for v in hi]}
    as_arrays = {"handle_min": np.asarray(lo, dtype=kind), "handle_max": np.asarray(hi, dtype=kind)}
    params = dict(zip(("dx", "dy", "dz"), offset))
    a = explain(drawer_model, as_lists, {k: float(v) for k, v in params.items()}, with_counterfactual=False).to_json()
    b = explain(drawer_model, as_arrays, {k: kind(v) for k, v in params.items()}, with_counterfactual=False).to_json()
    assert a == b


def test_numpy_values_that_are_not_numbers_are_refused(drawer_model):
    with pytest.raises(InputError) as err:
        explain(drawer_model, drawer_context(), {"dx": np.bool_(True), "dy": 0.0, "dz": 0.0})
    assert err.value.field == "parameters.dx"
    with pytest.raises(InputError) as err:
        explain(drawer_model, {**drawer_context(), "handle_min": np.zeros((1, 3))}, GOOD)
    assert err.value.field == "context.handle_min" and "(1, 3)" in err.value.message
    with pytest.raises(InputError) as err:
        explain(drawer_model, {**drawer_context(), "handle_min": np.array([0.7, np.nan, 0.6])}, GOOD)
    assert err.value.field == "context.handle_min[1]"


@pytest.mark.parametrize("name", ["", "  "])
def test_an_empty_object_name_is_refused_by_the_core(grasp_spec, name, tmp_path, capsys):
    """The same rule as the REST schema's, for the Python API and the CLI."""

    records = grasp_experiences(30, seed=1)
    records[3] = dict(records[3], object=name)
    with pytest.raises(ExperienceError) as err:
        learn_model(grasp_spec, records)
    assert err.value.field == "experiences[3].object" and "must name an object" in err.value.message
    path = write_jsonl(tmp_path / "e.jsonl", records)
    assert main(["learn", path, "--action", "grasp_handle", "--out", str(tmp_path / "m.json")]) == 2
    assert "must name an object" in capsys.readouterr().err


BAD_SEEDS = [-1, 2**63, 1.5, "1", True]


@pytest.mark.parametrize("seed", BAD_SEEDS)
def test_a_bad_seed_is_an_input_error_naming_seed(drawer_model, seed):
    """numpy's own answer to a negative seed is a bare ValueError: every seeded verb checks first."""

    for call in (
        lambda: sample_parameters(drawer_model, drawer_context(), seed=seed),
        lambda: diagnose(drawer_model, drawer_context(), GOOD, seed=seed),
        lambda: suggest_parameters(drawer_model, drawer_context(), seed=seed),
    ):
        with pytest.raises(InputError) as err:
            call()
        assert err.value.field == "seed"


@given(seed=st.integers(0, 2**63 - 1))
@settings(max_examples=25, deadline=None)
def test_every_seed_in_range_is_taken(drawer_model, seed):
    assert sample_parameters(drawer_model, drawer_context(), seed=seed).parameters.shape == (1, 3)


@pytest.mark.parametrize(
    "argv",
    [
        ["sample", "MODEL", "--context", "CTX", "--seed", "-1"],
        ["sample", "MODEL", "--context", "CTX", "--seed", "99999999999999999999999"],
        ["diagnose", "MODEL", "--context", "CTX", "--parameters", json.dumps(GOOD), "--seed", "-1"],
        ["experiment", "drawer_handle", "--train", "2", "--eval", "1", "--seed", "-1"],
        ["collect", "drawer_handle", "--episodes", "1", "--seed", "-1", "--out", "OUT"],
    ],
)
def test_a_bad_seed_on_the_command_line_names_the_flag(drawer_model, tmp_path, capsys, argv):
    path = tmp_path / "m.json"
    drawer_model.save(path)
    argv = [{"MODEL": str(path), "CTX": json.dumps(drawer_context()), "OUT": str(tmp_path / "c.jsonl")}.get(a, a) for a in argv]
    assert main(argv) == 2
    assert capsys.readouterr().err.startswith("execplain: error: --seed: must be an integer")


@pytest.mark.parametrize("noise", [-1.0, 0.0, math.nan, math.inf, "0.1", True])
def test_a_bad_noise_is_an_input_error_naming_noise(grasp_spec, noise):
    with pytest.raises(InputError) as err:
        learn_model(grasp_spec, grasp_experiences(30, seed=1), noise=noise)
    assert err.value.field == "noise"
