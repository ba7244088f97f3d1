"""The GP success model and model JSON: exact predictions after a round trip, never pickle."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel

from execplain.reasoning.model import ExecutionModel
from execplain.reasoning.success import SuccessModel, fit_success_model
from execplain.rules.errors import ModelFormatError
from tests.conftest import drawer_context, pull_context


def test_numpy_prediction_equals_scikit_learn(drawer_model):
    sm = drawer_model.success_model
    gpr = GaussianProcessRegressor(ConstantKernel(sm.constant, "fixed") * RBF(sm.length_scale, "fixed"), alpha=sm.noise, optimizer=None)
    gpr.fit(sm.X, sm.y)
    Xs = np.random.default_rng(0).uniform(-0.3, 0.3, (64, 3))
    mean, std = sm.predict(Xs, clip=False)
    ref_mean, ref_std = gpr.predict(Xs, return_std=True)
    assert np.allclose(mean, ref_mean, atol=1e-9) and np.allclose(std, ref_std, atol=1e-9)


def test_reported_success_stays_in_the_unit_interval(drawer_model):
    sm = drawer_model.success_model
    raw, _ = sm.predict(sm.X, clip=False)
    mean, _ = sm.predict(sm.X)
    assert raw.max() > 1.0 and 0.0 <= mean.min() and mean.max() <= 1.0  # the overshoot exists and is clipped
    assert np.array_equal(mean, np.clip(raw, 0, 1))


def test_hyperparameters_are_optimised(drawer_model):
    sm = drawer_model.success_model
    assert sm.constant != 1.0 and np.isfinite(sm.log_marginal_likelihood)


def test_training_points_are_predicted_near_their_labels(drawer_model):
    sm = drawer_model.success_model
    assert np.mean((sm.train_mean > 0.5) == (sm.y > 0.5)) > 0.9


def test_noise_term_keeps_std_at_training_points_usable():
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (40, 2))
    y = (np.abs(X).max(1) < 0.5).astype(float)
    assert fit_success_model(X, y, noise=1e-10).train_std.max() < 1e-3  # what sklearn's default alpha gives
    assert fit_success_model(X, y, noise=0.02).train_std.min() > 1e-2


@pytest.mark.parametrize("name", ["drawer_model", "pull_model"])
def test_json_round_trip_predicts_exactly_what_was_saved(request, name):
    model = request.getfixturevalue(name)
    doc = json.loads(json.dumps(model.to_json()))
    again = ExecutionModel.from_json(doc)
    X = model.success_model.X + 0.01
    assert all(np.array_equal(a, b) for a, b in zip(model.success_model.predict(X), again.success_model.predict(X)))
    assert again.program == model.program
    assert again.to_json() == doc
    ctx = drawer_context() if name == "drawer_model" else pull_context(0.05, 0.42)  # edge = 0.37 + rx, as in the data
    assert [s.parameters for s in again.sample(ctx, count=5, seed=3)] == [s.parameters for s in model.sample(ctx, count=5, seed=3)]


def test_model_json_contract(pull_model):
    doc = pull_model.to_json()
    assert doc["schema_version"] == 1 and doc["action"] == "pull"
    lit = doc["modes"]["short"]["preconditions"][0]
    assert set(lit) >= {"relation", "value", "probability", "entropy"}
    assert {"value": "short"}.items() <= next(p for p in doc["modes"]["short"]["preconditions"] if p["relation"] == "duration").items()


def test_wrong_schema_version_and_corruption_are_refused(drawer_model):
    doc = drawer_model.to_json()
    with pytest.raises(ModelFormatError, match="schema_version"):
        ExecutionModel.from_json({**doc, "schema_version": 99})
    with pytest.raises(ModelFormatError, match="format"):
        ExecutionModel.from_json({"hello": 1})
    bad = json.loads(json.dumps(doc))
    bad["success_model"]["y"][0] = 1 - bad["success_model"]["y"][0]
    with pytest.raises(ModelFormatError, match="differ"):
        ExecutionModel.from_json(bad)
    bad = json.loads(json.dumps(doc))
    bad["modes"]["default"]["preconditions"][0]["relation"] = "nonsense"
    with pytest.raises(Exception, match="nonsense"):
        ExecutionModel.from_json(bad)


def test_success_model_from_json_rejects_shape_mismatch(drawer_model):
    d = drawer_model.success_model.to_json()
    d["length_scale"] = [1.0]
    with pytest.raises(ModelFormatError):
        SuccessModel.from_json(d)
