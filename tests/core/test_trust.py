"""Decisions a robot can trust: guided never leaves the range the robot tried, the severity model
S bounds every sample's risk and travels in the model document, and nothing outside the spec is
accepted (in Python; tests/service/test_trust.py over REST, tests/core/test_cli.py's CLI)."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from execplain.reasoning import ExecutionModel, Guided, diagnose, explain, learn_model, sample_parameters, sampler_for, update_model
from execplain.reasoning.sample import NONFINITE
from execplain.reasoning.severity import DEFAULT_MAX_SEVERE_RISK, SEVERE_RISK, severe_risk
from execplain.reasoning.success import SuccessModel
from execplain.rules.errors import InputError, ModelFormatError, SamplingError
from execplain.rules.spec import spec_from_dict
from execplain.service.cli import main
from tests.conftest import drawer_context

SEED_MODEL = Path("service/seed_data/models/drawer_handle.json")
SLOW_EXAMPLES = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _with(model: ExecutionModel, X: np.ndarray, severity: SuccessModel | None = None) -> ExecutionModel:
    """``model``'s R and F's hyperparameters conditioned on new training inputs X (no refit: fast)."""
    sm = model.success_model
    F = SuccessModel(X, sm.y, sm.constant, sm.length_scale, sm.noise, float("nan"))
    return ExecutionModel(
        model.spec, model.preconditions, F, object_name=model.object_name, train_modes=model.train_modes, severity_model=severity
    )


@SLOW_EXAMPLES
@given(centre=st.floats(-0.02, 0.02), width=st.floats(0.0, 0.03), dim=st.sampled_from([1, 2]), seed=st.integers(0, 2**16))
def test_no_guided_sample_leaves_a_narrow_interval_the_robot_tried(drawer_model, centre, width, dim, seed):
    rng = np.random.default_rng(seed)
    X = drawer_model.success_model.X.copy()
    X[:, dim] = centre + rng.uniform(-width / 2, width / 2, X.shape[0])  # the teacher varied this parameter little
    model = _with(drawer_model, X)
    try:
        res = sample_parameters(model, drawer_context(), count=10, seed=seed)
    except SamplingError:
        return  # nothing inside the interval passes R and F: no sample at all is no sample outside
    lo, hi = X.min(axis=0), X.max(axis=0)
    assert ((res.parameters >= lo) & (res.parameters <= hi)).all()


def test_refusals_beyond_the_range_are_counted_in_the_robots_words(drawer_model):
    X = drawer_model.success_model.X.copy()
    X[:, 2] = np.linspace(-0.016, 0.017, X.shape[0])
    res = sample_parameters(_with(drawer_model, X), drawer_context(), count=10, seed=0, trace=True)
    words = [k for k in res.by_literal if k.startswith("dz ") and k.endswith("the range the robot tried")]
    assert words and all(res.by_literal[k] > 0 for k in words)
    assert any(r.reasons[0] in ("dz above the range the robot tried", "dz below the range the robot tried") for r in res.rejections)


def _severity(X: np.ndarray, centre: np.ndarray, radius: float) -> SuccessModel:
    severe = (np.linalg.norm(X - centre[None, :], axis=1) < radius).astype(float)
    return SuccessModel(X, severe, 0.25, np.full(X.shape[1], radius), 0.01, float("nan"))


@SLOW_EXAMPLES
@given(
    cx=st.floats(-0.2, -0.05),
    cy=st.floats(-0.1, 0.1),
    radius=st.floats(0.02, 0.08),
    bound=st.floats(0.02, 0.6),
    seed=st.integers(0, 2**16),
)
def test_no_sample_has_a_predicted_severe_risk_above_the_bound(drawer_model, cx, cy, radius, bound, seed):
    X = drawer_model.success_model.X
    S = _severity(X, np.array([cx, cy, 0.0]), radius)
    model = _with(drawer_model, X, S)
    try:
        res = sample_parameters(model, drawer_context(), Guided(max_severe_risk=bound), count=8, seed=seed)
    except SamplingError as exc:
        assert SEVERE_RISK in exc.by_literal or exc.by_literal  # refused, and said why
        return
    assert res.severe_risk is not None and (res.severe_risk <= bound).all()
    again = severe_risk(S, res.parameters)  # the reported risk is S's at the sample
    np.testing.assert_allclose(res.severe_risk, again, rtol=0, atol=1e-12)
    assert all(s.severe_risk is not None and s.severe_risk <= bound for s in res.samples)


def test_the_paper_samplers_take_no_severity_bound_unless_asked(drawer_model):
    X = drawer_model.success_model.X
    model = _with(drawer_model, X, _severity(X, np.array([-0.14, 0.0, 0.0]), 0.06))
    plain = sample_parameters(model, drawer_context(), sampler_for("r_plus"), count=10, seed=0)
    without = sample_parameters(_with(drawer_model, X), drawer_context(), sampler_for("r_plus"), count=10, seed=0)
    assert np.array_equal(plain.parameters, without.parameters) and SEVERE_RISK not in plain.by_literal
    bounded = sampler_for("r_plus", max_severe_risk=0.1)
    assert bounded.max_severe_risk == 0.1 and sampler_for("r_plus").max_severe_risk is None
    assert Guided().max_severe_risk == DEFAULT_MAX_SEVERE_RISK


@pytest.mark.parametrize("bad", [-0.1, 1.01, float("nan"), "0.2", True])
def test_a_bad_severity_bound_names_max_severe_risk(bad):
    with pytest.raises(InputError) as err:
        Guided(max_severe_risk=bad)
    assert err.value.field == "max_severe_risk"


def test_an_old_document_without_a_severity_model_loads_writes_and_samples_as_before():
    doc = json.loads(SEED_MODEL.read_text())
    doc.pop("severity_model")  # a document of before the severity model: the shipped one without S
    model = ExecutionModel.from_json(doc)
    written = model.to_json()
    assert model.severity_model is None and written.keys() == doc.keys()  # no severity_model written where there is none
    assert {k: v for k, v in written.items() if k != "success_model"} == {k: v for k, v in doc.items() if k != "success_model"}
    default = sample_parameters(model, drawer_context(), count=10, seed=3)
    unbounded = sample_parameters(model, drawer_context(), Guided(max_severe_risk=None), count=10, seed=3)
    assert np.array_equal(default.parameters, unbounded.parameters) and default.severe_risk is None
    assert all(s.severe_risk is None for s in default.samples)


def test_a_model_learned_with_severe_failures_carries_s_through_its_document(grasp_spec, drawer_experiences):
    assert any(r["severity"] == "severe" for r in drawer_experiences)
    model = learn_model(grasp_spec, drawer_experiences, "drawer_handle")
    doc = json.loads(json.dumps(model.to_json(), allow_nan=False))
    assert "severity_model" in doc
    again = ExecutionModel.from_json(doc)
    x = model.success_model.X[:5]
    np.testing.assert_allclose(severe_risk(again.severity_model, x), severe_risk(model.severity_model, x), atol=1e-12)
    a = sample_parameters(model, drawer_context(), count=5, seed=1)
    b = sample_parameters(again, drawer_context(), count=5, seed=1)
    np.testing.assert_allclose(a.parameters, b.parameters, atol=1e-12)
    broken = copy.deepcopy(doc)
    broken["severity_model"]["train_mean"][0] += 0.5
    with pytest.raises(ModelFormatError) as err:
        ExecutionModel.from_json(broken)
    assert err.value.field == "severity_model"


def test_a_model_without_severe_failures_has_no_s(grasp_spec, drawer_experiences):
    calm = [r for r in drawer_experiences if r["severity"] != "severe"]
    assert learn_model(grasp_spec, calm, "drawer_handle").severity_model is None


@given(dx=st.one_of(st.floats(-1e308, -0.4000001), st.floats(0.4000001, 1e308)))
@settings(max_examples=25, deadline=None)
def test_out_of_bounds_parameters_are_never_accepted_and_never_nan(drawer_model, dx):
    params = {"dx": dx, "dy": 0.0, "dz": 0.0}
    e = explain(drawer_model, drawer_context(), params, with_counterfactual=False)
    doc = json.dumps(e.to_json(), allow_nan=False)
    assert not e.accepted and any(r.startswith("dx = ") and "[-0.4, 0.4]" in r for r in e.refusals)
    assert "nan" not in e.text.lower() and "nan" not in doc.lower()
    assert not drawer_model.check(drawer_context(), params).accepted
    a = drawer_model.assess(drawer_context(), [params])
    assert not a.admissible[0] and math.isfinite(a.mean[0]) and math.isfinite(a.std[0])
    mean, std = drawer_model.predict(drawer_context(), [params])
    assert np.isfinite(mean).all() and np.isfinite(std).all()


def test_diagnose_names_out_of_bounds_parameters_without_nan(drawer_model):
    d = diagnose(drawer_model, drawer_context(), {"dx": -1e308, "dy": 0.0, "dz": 0.0})
    json.dumps(d.to_json(), allow_nan=False)
    assert d.refusals and d.refusals[0].startswith("dx = ") and "nan" not in d.text.lower()


def _root_spec():
    """A toy action whose relation sqrt(c - a) is undefined for a > c."""
    return spec_from_dict(
        {
            "name": "toy_root",
            "kind": "free",
            "context": [{"name": "c", "size": 1}],
            "parameters": [{"name": "a", "low": -2.0, "high": 2.0}],
            "features": [{"name": "a", "expr": "a"}],
            "relations": [{"name": "shallow", "expr": "sqrt(c - a)", "op": "<", "threshold": 0.5}],
        }
    )


def test_a_relation_that_is_not_finite_is_a_violated_literal_never_accepted():
    spec = _root_spec()
    rng = np.random.default_rng(0)
    a = rng.uniform(-2.0, 0.99, 60)
    # sqrt(1 - a) < 0.5 iff a > 0.75: a learned precondition "not shallow" then holds for NaN comparisons unless checked
    records = [{"action": "toy_root", "context": {"c": 1.0}, "parameters": {"a": float(v)}, "success": bool(v < 0.5)} for v in a]
    model = learn_model(spec, records)
    lits = {lit.relation: lit.value for lit in model.literals("default")}
    assert lits.get("shallow") is False
    e = explain(model, {"c": 1.0}, {"a": 1.5})  # sqrt(-0.5): not a number
    doc = e.to_json()
    json.dumps(doc, allow_nan=False)
    lit = next(l for l in doc["literals"] if l["relation"] == "shallow")
    assert lit["finite"] is False and lit["holds"] is False and lit["quantity"]["value"] is None and lit["margin"] == 0.0
    assert not e.accepted and "nan" not in e.text.lower()
    assert not model.check({"c": 1.0}, {"a": 1.5}).accepted


def test_sampling_never_returns_a_candidate_whose_relation_is_not_finite():
    spec = _root_spec()
    rng = np.random.default_rng(1)
    a = rng.uniform(-2.0, 2.0, 60)  # the robot tried a > 1 too (its relation was then undefined)
    records = [{"action": "toy_root", "context": {"c": 1.0}, "parameters": {"a": float(v)}, "success": bool(v > 1.2)} for v in a]
    model = learn_model(spec, records)
    for sampler in (sampler_for("guided"), sampler_for("r_minus")):
        try:
            res = sample_parameters(model, {"c": 1.0}, sampler, count=5, seed=0)
        except SamplingError as exc:
            assert NONFINITE in exc.by_literal or exc.by_literal
            continue
        assert (res.parameters[:, 0] <= 1.0).all()


def test_an_update_carries_s_forward_and_a_first_severe_failure_brings_one(grasp_spec, drawer_experiences):
    with_s = learn_model(grasp_spec, drawer_experiences[:60], "drawer_handle")
    newer = update_model(with_s, drawer_experiences[60:])
    assert newer.severity_model is not None and newer.severity_model.n_train == len(drawer_experiences)
    calm = [r for r in drawer_experiences[:60] if r["severity"] != "severe"]
    first = update_model(learn_model(grasp_spec, calm, "drawer_handle"), drawer_experiences[60:])
    assert first.severity_model is not None and "parent had no severity model" in first.metadata["update"]["severity_model"]


@pytest.fixture(scope="module")
def severe_file(tmp_path_factory, grasp_spec, drawer_experiences) -> str:
    path = tmp_path_factory.mktemp("trust") / "drawer.json"
    learn_model(grasp_spec, drawer_experiences, "drawer_handle").save(path)
    return str(path)


def test_the_cli_samples_within_max_severe_risk_and_reports_each_risk(severe_file, capsys):
    ctx = json.dumps(drawer_context())
    assert main(["sample", severe_file, "--context", ctx, "--count", "4", "--max-severe-risk", "0.1"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(rows) == 4 and all(0.0 <= r["severe_risk"] <= 0.1 for r in rows)
    for bad in ("1.5", "nan"):
        assert main(["sample", severe_file, "--context", ctx, "--max-severe-risk", bad]) == 2
        assert "--max-severe-risk" in capsys.readouterr().err


def test_the_cli_never_accepts_out_of_bounds_parameters(severe_file, capsys):
    ctx = json.dumps(drawer_context())
    assert main(["explain", severe_file, "--context", ctx, "--parameters", '{"dx": -1e308, "dy": 0, "dz": 0}', "--json"]) == 0
    out = capsys.readouterr().out
    e = json.loads(out)
    assert e["accepted"] is False and e["refusals"][0].startswith("dx = ") and "nan" not in out.lower()
    assert main(["check", severe_file, "--context", ctx, "--parameters", '{"dx": -5, "dy": 0, "dz": 0}']) == 0
    assert json.loads(capsys.readouterr().out)["accepted"] is False
    assert main(["explain", severe_file, "--context", ctx, "--parameters", '{"dx": -0.1, "dy": 0, "dz": 0}', "--max-severe-risk", "2"]) == 2
    assert "--max-severe-risk" in capsys.readouterr().err
