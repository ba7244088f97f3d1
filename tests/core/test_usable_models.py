"""Learning never returns a model that cannot be used: a fit that fails, non-finite features or
a too-small noise are LearningError/InputError naming the cause; wide specs (ordinal relations and
modes with more than 127 values, more qualitative states than an int64 holds) learn models whose
verdicts are right and that reload."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
import sklearn.gaussian_process

import execplain.reasoning.model as model_module
from execplain.reasoning.model import ExecutionModel, learn_model
from execplain.reasoning.success import NOISE_MIN, fit_success_model
from execplain.rules import spec_check
from execplain.rules.errors import InputError, LearningError, SpecError
from execplain.rules.expressions import compile_expression
from execplain.rules.spec import load_action, spec_from_dict
from tests.synthetic import grasp_experiences, pull_experiences

PULL_SPEC = json.loads(json.dumps(load_action("pull").source))
GRASP_SPEC = json.loads(json.dumps(load_action("grasp_handle").source))


@pytest.fixture
def wide_limits(monkeypatch):
    """Specs as wide as these tests need, where the validator caps spec sizes."""
    limits = getattr(spec_check, "SPEC_LIMITS", None)
    if limits is not None:
        for key in ("relation_values", "mode_values", "relations"):
            if key in limits:
                monkeypatch.setitem(limits, key, 2000)


@pytest.mark.parametrize("noise", [1e-300, 1.4e-45, 0.0, NOISE_MIN / 2, float("nan"), 10**400])
def test_a_noise_below_the_floor_is_refused_naming_noise(noise):
    with pytest.raises(InputError) as info:
        learn_model(load_action("pull"), pull_experiences(40, seed=1), noise=noise)
    assert info.value.field == "noise"


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
def test_the_noise_floor_fits_repeated_experiences():
    records = pull_experiences(40, seed=2) * 6  # every row six times: a singular kernel matrix without the jitter
    model = learn_model(load_action("pull"), records, noise=NOISE_MIN)
    assert np.isfinite(model.success_model.train_mean).all()


def test_a_fit_that_cannot_be_factored_names_noise(monkeypatch):
    def refuse(self, X, y):
        raise np.linalg.LinAlgError("not positive definite")

    monkeypatch.setattr(sklearn.gaussian_process.GaussianProcessRegressor, "fit", refuse)
    X = np.random.default_rng(0).random((10, 2))
    with pytest.raises(InputError, match="give a larger noise") as info:  # the caller's setting: 422 over REST
        fit_success_model(X, np.ones(10), noise=1e-6)
    assert info.value.field == "noise"
    with pytest.raises(InputError, match="give a larger noise") as learned:  # the remedy is the same: 422 naming noise
        fit_success_model(X, np.ones(10))
    assert learned.value.field == "noise"


def test_a_feature_that_is_not_finite_is_a_learning_error_naming_the_experience():
    raw = copy.deepcopy(PULL_SPEC)
    raw["name"] = "pull_inverse_edge"
    raw["features"].insert(0, {"name": "edge_closeness", "expr": "1 / edge_distance", "unit": "1/m"})
    spec = spec_from_dict(raw)
    records = [dict(r, action=spec.name) for r in pull_experiences(30, seed=3)]
    records[4]["context"]["edge_distance"] = 0.0  # finite experience, infinite feature
    with np.errstate(divide="ignore"), pytest.raises(LearningError, match="edge_closeness") as info:
        learn_model(spec, records)
    assert info.value.field == "experiences[4]"


def test_an_unusable_fitted_state_is_refused_before_the_model_is_returned(monkeypatch):
    real = model_module.fit_success

    def poisoned(*args, **kwargs):
        success, centres = real(*args, **kwargs)
        object.__setattr__(success, "train_mean", np.full_like(success.train_mean, np.nan))
        return success, centres

    monkeypatch.setattr(model_module, "fit_success", poisoned)
    with pytest.raises(InputError, match="would not be usable") as info:  # 422: F cannot be fit, nothing stored
        learn_model(load_action("pull"), pull_experiences(40, seed=4))
    assert info.value.field == "experiences"


def _wide_ordinal_spec(values: int) -> dict:
    raw = copy.deepcopy(PULL_SPEC)
    raw["name"] = "pull_fine_duration"
    rel = next(r for r in raw["relations"] if r["name"] == "duration")
    rel["cuts"] = [round(0.005 * i, 3) for i in range(1, values)]
    rel["values"] = [f"d{i}" for i in range(values)]
    rel.pop("text", None)
    return raw


def test_an_ordinal_relation_with_200_values_learns_counts_by_value_and_reloads(wide_limits):
    spec = spec_from_dict(_wide_ordinal_spec(200))
    records = [dict(r, action=spec.name) for r in pull_experiences(150, seed=5)]
    model = learn_model(spec, records)
    j = spec.relation_index("duration")
    durations = np.asarray([r["parameters"]["duration"] for r in records if r["success"]])
    codes = np.searchsorted(spec.relations[j].cuts, durations, side="right")
    assert codes.max() > 127  # beyond int8: the codes wrapped to negatives there
    counts = model.relation_counts.counts  # type: ignore[union-attr]
    assert int(counts[:, j, :].sum()) == durations.size and int(counts[:, j, codes.max()].sum()) == int((codes == codes.max()).sum())
    again = ExecutionModel.from_json(json.loads(json.dumps(model.to_json())))
    ctx, params = records[0]["context"], records[0]["parameters"]
    assert again.explain(ctx, params).accepted == model.explain(ctx, params).accepted


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
def test_a_mode_with_1000_values_learns_and_answers_in_its_high_modes(wide_limits):
    raw = copy.deepcopy(PULL_SPEC)
    raw["name"] = "pull_fine_modes"
    # 998 modes below zero that no distance reaches, then short and long: mode indices 998 and 999
    raw["mode"]["cuts"] = [float(i) for i in range(-998, 0)] + [0.15]
    raw["mode"]["values"] = [f"unreached{i}" for i in range(998)] + ["short", "long"]
    spec = spec_from_dict(raw)
    records = [dict(r, action=spec.name) for r in pull_experiences(150, seed=6)]
    model = learn_model(spec, records)
    assert ExecutionModel.from_json(json.loads(json.dumps(model.to_json()))).preconditions == model.preconditions
    long_record = next(
        r
        for r in records
        if r["success"] and np.hypot(*np.subtract(r["context"]["object_position"][:2], r["context"]["goal_position"][:2])) > 0.2
    )
    assert model.explain(long_record["context"], long_record["parameters"]).mode == "long"


def test_verdicts_stay_right_past_2_to_the_63_qualitative_states(wide_limits):
    """65 boolean relations: 2**65 states, more than an int64 key holds (the 65th relation's
    weight wrapped to 0, so states differing only there shared a cached verdict)."""
    raw = copy.deepcopy(GRASP_SPEC)
    raw["name"] = "grasp_many_relations"
    template = {"op": ">", "threshold": -1.0, "quantity": "dx", "unit": "m", "parameters": ["dx"]}
    raw["relations"] = [dict(template, name=f"always{j}", expr="dx") for j in range(64)]
    raw["relations"].append(dict(template, name="pushed_in", expr="dx", threshold=-0.1))
    raw["axioms"] = []
    spec = spec_from_dict(raw)
    records = [dict(r, action=spec.name) for r in grasp_experiences(60, seed=7)]
    for r in records:  # success exactly when dx > -0.1: pushed_in = true is a precondition
        r["success"] = r["parameters"]["dx"] > -0.1
        r["severity"] = "none" if r["success"] else "failure"
    model = learn_model(spec, records)
    states = np.ones((2, 65), dtype=spec.code_dtype)
    states[1, 64] = 0
    verdict = model.checker().check(states, np.zeros(2, dtype=spec.code_dtype))
    assert verdict.accepted.tolist() == [True, False]


@pytest.mark.parametrize("source", ["1" + "0" * 309 + " + dx", "dx * 1" + "0" * 400, "-1" + "0" * 320])
def test_an_expression_literal_beyond_a_float_is_a_spec_error_naming_the_field(source):
    with pytest.raises(SpecError, match="does not fit in a float") as info:
        compile_expression(source, "definitions.px")
    assert info.value.field == "definitions.px"


def test_an_infinite_float_literal_is_a_spec_error():
    with pytest.raises(SpecError, match="not finite"):
        compile_expression("dx * 1e999", "relations[0].expr")


def test_a_spec_with_a_long_literal_or_a_huge_cut_is_refused_naming_the_entry():
    raw = copy.deepcopy(GRASP_SPEC)
    raw["definitions"]["px"] = "bx + dx + 1" + "0" * 330
    with pytest.raises(SpecError) as info:
        spec_from_dict(raw)
    assert info.value.field == "definitions.px"
    raw = copy.deepcopy(PULL_SPEC)
    raw["mode"]["cuts"] = [10**5000]  # beyond float range and beyond Python's int-to-text limit
    with pytest.raises(SpecError, match="beyond a float's range") as info:
        spec_from_dict(raw)
    assert info.value.field == "mode.cuts[0]"
