"""Failure diagnosis: by violation (clingo minimal repairs), by falsification, and corrections."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.reasoning.diagnose import diagnose
from execplain.service.cli import main
from tests.conftest import drawer_context, pull_context


def test_offset_along_x_is_diagnosed_on_x_and_corrected_along_x_only(drawer_model):
    r = diagnose(drawer_model, drawer_context(), {"dx": 0.0, "dy": 0.02, "dz": 0.0})
    assert r.method == "violation"
    rels = {l.relation for d in r.diagnoses for l in d.literals}
    assert rels <= {"in_front_of_x", "centered_x", "behind_x"} and rels
    assert all(d.parameters == ("dx",) for d in r.diagnoses)
    assert set(r.correction.changed) == {"dx"}
    assert drawer_model.check(drawer_context(), r.correction.parameters).accepted


def test_axioms_give_several_minimal_repairs(pull_model):
    # the object starts 10 cm in front of the goal: not in_front_of_x is violated, and the axiom
    # "one of in_front_of_x, behind_x, centered_x" leaves two ways to repair it
    r = diagnose(pull_model, pull_context(-0.1), {"duration": 1.0})
    assert r.method == "violation" and len(r.diagnoses) == 2
    repairs = [{(l.relation, l.value) for l in d.literals} for d in r.diagnoses]
    assert {("in_front_of_x", False), ("behind_x", True)} in repairs and {("in_front_of_x", False), ("centered_x", True)} in repairs
    assert all(d.confidence == pytest.approx(0.5) and d.parameter is None for d in r.diagnoses)
    assert r.correction is None


def test_consistent_failure_goes_through_falsification(drawer_model):
    r = diagnose(drawer_model, drawer_context(), {"dx": -0.07, "dy": 0.0, "dz": 0.0}, seed=3)
    assert r.method == "falsification" and r.diagnoses
    top = r.diagnoses[0]
    assert 0.5 < top.confidence <= 1.0 and top.parameter == "dx"
    assert top.literals[0].relation in {"centered_x", "in_front_of_x"}
    assert r.correction is not None and r.correction.changed.get("dx", 0) < 0  # moved away from the x boundary
    assert drawer_model.check(drawer_context(), r.correction.parameters).accepted


def test_diagnosis_is_seeded(drawer_model):
    a = diagnose(drawer_model, drawer_context(), {"dx": -0.1, "dy": 0.05, "dz": 0.0}, seed=7).to_json()
    b = diagnose(drawer_model, drawer_context(), {"dx": -0.1, "dy": 0.05, "dz": 0.0}, seed=7).to_json()
    a.pop("seconds"), b.pop("seconds")
    assert a == b


@settings(max_examples=30, deadline=None)
@given(dx=st.floats(-0.4, 0.4), dy=st.floats(-0.3, 0.3), dz=st.floats(-0.3, 0.3), seed=st.integers(0, 1000))
def test_every_correction_is_accepted_by_clingo(drawer_model, dx, dy, dz, seed):
    r = diagnose(drawer_model, drawer_context(), {"dx": dx, "dy": dy, "dz": dz}, seed=seed, repetitions=8)
    if r.correction is not None:
        assert drawer_model.check(drawer_context(), r.correction.parameters).accepted
        names = {p for d in r.diagnoses for p in d.parameters}
        assert set(r.correction.changed) <= names


def test_pull_long_in_short_mode_is_corrected_by_duration(pull_model):
    r = diagnose(pull_model, pull_context(0.1), {"duration": 2.5})
    assert r.method == "violation" and r.diagnoses[0].parameter == "duration"
    assert r.correction.parameters["duration"] < 1.5 and pull_model.check(pull_context(0.1), r.correction.parameters).accepted


def test_cli_diagnose_json_contract(tmp_path, capsys, drawer_model):
    path = tmp_path / "m.json"
    path.write_text(json.dumps(drawer_model.to_json()))
    assert (
        main(["diagnose", str(path), "--context", json.dumps(drawer_context()), "--parameters", '{"dx": 0.0, "dy": 0, "dz": 0}', "--json"])
        == 0
    )
    doc = json.loads(capsys.readouterr().out)
    assert doc["method"] == "violation" and {"literals", "confidence", "parameter"} <= set(doc["diagnoses"][0])
    assert set(doc["correction"]) >= {"parameters", "success_mean"} and doc["text"]
    assert (
        main(
            [
                "diagnose",
                str(path),
                "--context",
                json.dumps(drawer_context()),
                "--parameters",
                '{"dx": 0.0, "dy": 0, "dz": 0}',
                "--outcome",
                '{"success": false, "severity": "severe"}',
            ]
        )
        == 0
    )
    assert capsys.readouterr().out.startswith("Outcome: severe.")
