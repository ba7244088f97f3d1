"""Why accepted / rejected, counterfactual fixes, rejection traces, exports."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pddl import parse_domain

from execplain.reasoning import learn_model, verify
from execplain.reasoning.explain import explain, format_change, format_quantity
from execplain.reasoning.export import export
from execplain.reasoning.ranking import data_range
from execplain.reasoning.sample import sample_parameters
from execplain.rules.spec import load_action
from execplain.service.cli import main
from tests.conftest import drawer_context, pull_context
from tests.synthetic import grasp_experiences


def test_gripper_above_the_handle_is_rejected_and_lowered(drawer_model):
    e = explain(drawer_model, drawer_context(), {"dx": -0.12, "dy": 0.0, "dz": 0.042})
    assert not e.accepted and [v.relation for v in e.violated] == ["above"]
    assert e.violated[0].to_asp() == "violated(0,above,false)" == e.to_json()["violated"][0]["atom"]
    above = next(l for l in e.literals if l.relation == "above")
    assert above.expected is False and above.actual is True and not above.holds
    assert above.quantity["value"] == pytest.approx(0.032) and above.quantity["unit"] == "m"
    assert above.margin == pytest.approx(-0.032)
    assert "+3.2 cm" in above.text and "requires that the gripper is not above" in above.text
    cf = e.counterfactual
    assert cf.verified and set(cf.changed) == {"dz"} and cf.changed["dz"] < -0.032
    assert drawer_model.check(drawer_context(), cf.parameters).accepted


def test_accepted_explanation_lists_every_literal_with_its_margin(drawer_model):
    e = explain(drawer_model, drawer_context(), {"dx": -0.12, "dy": 0.0, "dz": 0.0})
    assert e.accepted and e.counterfactual is None and not e.violated
    assert len(e.literals) == len(drawer_model.literals("default")) and all(l.holds and l.margin >= 0 for l in e.literals)
    assert e.text.startswith("Accepted in mode default")


def test_long_duration_in_short_mode_is_fixed_by_shortening(pull_model):
    e = explain(pull_model, pull_context(0.1), {"duration": 2.1})
    assert not e.accepted and e.mode == "short"
    assert e.violated[0] == ("duration", "short", "long")
    dur = next(l for l in e.literals if l.relation == "duration")
    assert dur.quantity == {"name": "duration", "value": 2.1, "unit": "s"} and dur.margin == pytest.approx(-0.6)
    assert e.counterfactual.verified and e.counterfactual.parameters["duration"] < 1.5


def test_context_violation_has_no_fix_and_names_the_literal(pull_model):
    e = explain(pull_model, pull_context(-0.2), {"duration": 2.0})
    assert not e.accepted and e.counterfactual is not None and e.counterfactual.parameters is None
    assert "not in_front_of_x" in e.counterfactual.reason and e.to_json()["counterfactual"] is None
    assert "No fix" in e.text


def test_observed_values_come_from_clingo(drawer_model, monkeypatch):
    real = verify.Checker._verdict

    def tampered(self, shown):  # clingo's model is the only source of observed values
        v = real(self, shown)
        return verify.Verdict(v.accepted, v.mode, {k: "true" for k in v.observed}, v.violated, v.satisfied)

    fresh = type(drawer_model).from_json(drawer_model.to_json())
    monkeypatch.setattr(verify.Checker, "_verdict", tampered)
    e = explain(fresh, drawer_context(), {"dx": -0.12, "dy": 0.0, "dz": 0.0})
    assert all(l.actual is True for l in e.literals)


@settings(max_examples=40, deadline=None)
@given(dx=st.floats(-0.4, 0.4), dy=st.floats(-0.4, 0.4), dz=st.floats(-0.4, 0.4))
def test_every_counterfactual_is_accepted_by_clingo(drawer_model, dx, dy, dz):
    e = explain(drawer_model, drawer_context(), {"dx": dx, "dy": dy, "dz": dz})
    if e.accepted:
        return
    cf = e.counterfactual
    assert cf.parameters is not None and cf.verified
    assert drawer_model.check(drawer_context(), cf.parameters).accepted
    unchanged = {"dx", "dy", "dz"} - set(cf.changed)
    assert all(cf.parameters[p] == {"dx": dx, "dy": dy, "dz": dz}[p] for p in unchanged)


@settings(max_examples=30, deadline=None)
@given(rx=st.floats(0.0, 0.4), t=st.floats(0.0, 6.0))
def test_pull_counterfactuals_keep_the_constraints_and_verify(pull_model, rx, t):
    e = explain(pull_model, pull_context(rx), {"duration": t})
    if not e.accepted:
        assert e.counterfactual.verified and pull_model.check(pull_context(rx), e.counterfactual.parameters).accepted


def test_rejection_trace_answers_why_candidate_k(drawer_model):
    result = sample_parameters(drawer_model, drawer_context(), count=20, seed=1, trace=True)
    rej = result.rejections[0]
    assert result.rejection(rej.id) is rej and rej.reasons
    e = explain(drawer_model, drawer_context(), rej.parameters)
    if not any("bound" in r for r in rej.reasons):
        assert not e.accepted and {v.relation for v in e.violated} == {r for r, _, _ in rej.violated}
    assert sum(result.by_literal.values()) >= len(result.rejections)
    with pytest.raises(KeyError):
        result.rejection(10**9)


def test_pddl_export_parses_with_the_pddl_package(pull_model, tmp_path):
    path = tmp_path / "d.pddl"
    path.write_text(export(pull_model, "pddl"))
    domain = parse_domain(str(path))
    (action,) = domain.actions
    assert action.name == "pull" and "duration-short" in str(action.precondition) and "no effects" in path.read_text()


def test_asp_export_runs_on_the_clingo_command_line(drawer_model, tmp_path):
    path = tmp_path / "m.lp"
    path.write_text(export(drawer_model, "asp"))
    out = subprocess.run([sys.executable, "-m", "clingo", str(path)], capture_output=True, text=True, timeout=60)
    assert "SATISFIABLE" in out.stdout and "error" not in out.stderr.lower() and "info" not in out.stderr, out.stderr


def test_text_export_has_support_and_entropy(fridge_model):
    text = export(fridge_model, "text")
    assert "centered_y" in text and "H=0.000" in text and "support" in text


def test_cli_explain_json_contract(tmp_path, capsys, drawer_model):
    path = tmp_path / "m.json"
    path.write_text(json.dumps(drawer_model.to_json()))
    assert (
        main(
            [
                "explain",
                str(path),
                "--context",
                json.dumps(drawer_context()),
                "--parameters",
                '{"dx": -0.12, "dy": 0, "dz": 0.05}',
                "--json",
            ]
        )
        == 0
    )
    doc = json.loads(capsys.readouterr().out)
    assert {"accepted", "mode", "literals", "violated", "counterfactual", "text"} <= set(doc)
    assert set(doc["literals"][0]) == {"relation", "expected", "actual", "holds", "quantity", "margin", "finite", "text"}
    assert doc["counterfactual"]["verified"] is True and "success_mean" in doc["counterfactual"]
    assert (
        main(["explain", str(path), "--context", json.dumps(drawer_context()), "--parameters", '{"dx": -0.12, "dy": 0, "dz": 0.05}']) == 0
    )
    assert "Rejected" in capsys.readouterr().out
    for fmt in ("asp", "pddl", "text"):
        assert main(["export", str(path), "--format", fmt]) == 0
        assert capsys.readouterr().out


def test_thin_handle_box_still_gets_a_fix_and_untouched_parameters_stay(drawer_model):
    # a 2 cm tall box: "not above and not below" leaves a 2 cm band, narrower than twice the margin
    ctx = {"handle_min": [0.70, -0.15, 0.69], "handle_max": [0.72, 0.15, 0.71]}
    e = explain(drawer_model, ctx, {"dx": 0.0, "dy": 0.0, "dz": 0.0})
    cf = e.counterfactual
    assert not e.accepted and cf.verified and set(cf.changed) == {"dx"}
    e = explain(drawer_model, ctx, {"dx": -0.12, "dy": 0.0, "dz": 0.02})
    assert e.counterfactual.verified and 0.69 < 0.70 + e.counterfactual.parameters["dz"] < 0.71


def test_a_fix_in_seconds_is_written_with_its_sign():
    """A change of a duration is signed (+0.55 s), unlike the duration itself (0.55 s): without
    the sign a change reads as the value to set."""

    assert format_change(0.55, "s") == "+0.55 s" and format_change(-0.55, "s") == "-0.55 s"
    assert format_quantity(0.55, "s") == "0.55 s"
    assert format_change(0.04, "m") == format_quantity(0.04, "m") == "+4.0 cm"
    assert format_change(0.5, "rad") == "+0.500 rad"


def test_a_fix_f_expects_to_fail_says_so():
    """R's smallest fix can sit where F predicts failure: the text says so instead of offering it plainly."""
    m = learn_model(load_action("grasp_handle"), grasp_experiences(80, seed=3), "drawer_handle")
    ctx = {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}
    e = explain(m, ctx, {"dx": -0.12, "dy": 0.0, "dz": 0.08})
    assert e.counterfactual is not None and e.counterfactual.verified and e.counterfactual.success_mean < 0.5
    fix = next(line for line in e.text.splitlines() if line.startswith("Fix:"))
    assert "F expects it to fail too" in fix and "below tau 0.5" in fix
    good = explain(m, ctx, {"dx": -0.12, "dy": 0.0, "dz": 0.0}, tau=0.0)  # any fix meets tau 0
    assert all("F expects it to fail" not in line for line in good.text.splitlines())


@given(value=st.floats(-5.0, 5.0, allow_nan=False), unit=st.sampled_from(["m", "s", "rad", ""]))
def test_a_printed_zero_has_no_minus_sign(value, unit):
    """-0.0004 m prints as +0.0 cm, not -0.0 cm; every other value keeps its sign."""

    for text in (format_quantity(value, unit), format_change(value, unit)):
        number = float(text.split()[0])
        assert not text.startswith("-") or number < 0


@given(dx=st.floats(-2.0, 2.0, allow_nan=False))
def test_parameters_outside_their_bounds_are_named_in_the_explanation(drawer_model, dx):
    par = drawer_model.spec.parameters[0]
    e = explain(
        drawer_model,
        {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]},
        {"dx": dx, "dy": 0.0, "dz": 0.0},
        with_counterfactual=False,
    )
    assert ("is outside its bounds" in e.text) == (not par.low <= dx <= par.high)
    lo, hi = data_range(drawer_model.success_model, [0], np.asarray([par.high - par.low]))
    assert ("outside the range the robot tried" in e.text) == (par.low <= dx <= par.high and not lo[0] <= dx <= hi[0])
