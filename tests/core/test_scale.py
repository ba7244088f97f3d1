"""F at scale (sparse GP), R from counts, incremental updates."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.reasoning import ExecutionModel, learn_model, update_model
from execplain.reasoning.samplers import sampler_for
from execplain.reasoning.sparse import N_INDUCING, SparseSuccessModel, accumulate, fit_sparse_success_model, success_model_from_json
from execplain.reasoning.success import SuccessModel
from execplain.rules.counts import RelationCounts
from execplain.rules.errors import ModelFormatError
from execplain.rules.experiences import parse_experiences
from execplain.rules.learn import learn_preconditions
from execplain.rules.relations import environment, ground, ground_mode
from execplain.rules.spec import load_action
from tests.golden_pins import MODEL_RTOL, SAMPLE_ATOL, assert_close, check_pin
from tests.synthetic import grasp_experiences, pull_experiences

from .seed_samples import seed_samples

GOLDEN = Path(__file__).parent / "data" / "seed_samples.json"


@pytest.fixture(scope="module")
def grasp():
    return load_action("grasp_handle")


@pytest.fixture(scope="module")
def sparse_model(grasp):
    """A sparse model (max_exact below the data's size) on 1,200 analytic grasps."""
    return learn_model(grasp, grasp_experiences(1200, seed=3), "drawer_handle", max_exact=600)


@pytest.mark.golden
def test_shipped_models_give_the_pinned_samples_within_tolerance(remake_golden):
    check_pin(GOLDEN, seed_samples(), remake=remake_golden, atol=SAMPLE_ATOL)


@pytest.mark.golden
@pytest.mark.slow  # refits F on the seed experiences
def test_relearning_the_seed_experiences_gives_the_shipped_exact_model(grasp):
    records = [
        r for r in map(json.loads, Path("service/seed_data/experiences.jsonl").read_text().splitlines()) if r["object"] == "drawer_handle"
    ]
    shipped = json.loads(Path("service/seed_data/models/drawer_handle.json").read_text())
    doc = learn_model(grasp, records, "drawer_handle").to_json()
    assert doc["success_model"]["kind"] == "exact"
    keys = ("X", "y", "constant", "length_scale", "noise", "train_mean")
    got, want = ({k: d["success_model"][k] for k in keys} for d in (doc, shipped))
    assert_close(got, want, rtol=MODEL_RTOL, atol=SAMPLE_ATOL)
    assert_close(doc["modes"], shipped["modes"], rtol=MODEL_RTOL, atol=SAMPLE_ATOL)


def test_dtc_with_every_point_inducing_equals_the_exact_gp():
    rng = np.random.default_rng(0)
    g = np.linspace(-1, 1, 8)
    X = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)  # a grid: K_mm well conditioned at these length scales
    y = (np.abs(X).max(1) < 0.5).astype(float)
    exact = SuccessModel(X, y, 0.3, np.array([0.2, 0.3]), 1e-2, 0.0)
    S, b = accumulate(X, X, y, exact.length_scale, exact.constant)
    sparse = SparseSuccessModel(X, S, b, 64, float(y.sum()), 0.3, exact.length_scale, 1e-2, 0.0)
    Xs = rng.uniform(-1.5, 1.5, (50, 2))
    (m1, s1), (m2, s2) = exact.predict(Xs), sparse.predict(Xs)
    np.testing.assert_allclose(m2, m1, atol=1e-5)
    np.testing.assert_allclose(s2, s1, atol=1e-4)
    np.testing.assert_allclose(sparse.mean_gradient(Xs), exact.mean_gradient(Xs), atol=1e-3)


@pytest.mark.slow  # a sparse model of 1,200 experiences
def test_sparse_std_is_bounded_by_the_prior_and_grows_away_from_the_data(sparse_model):
    sm = sparse_model.success_model
    near = sm.Z[:20]
    far = sm.Z[:20] + 10 * sm.length_scale
    _, s_near = sm.predict(near)
    _, s_far = sm.predict(far)
    assert (s_near < s_far).all()
    np.testing.assert_allclose(s_far, np.sqrt(sm.constant), rtol=1e-3)
    assert (sm.train_std <= np.sqrt(sm.constant) + 1e-12).all()


@pytest.mark.slow  # a sparse model of 1,200 experiences
def test_sparse_kind_is_chosen_by_size_and_reported(sparse_model, grasp):
    doc = sparse_model.to_json()
    assert doc["success_model"]["kind"] == "sparse"
    assert doc["n_experiences"] == 1200
    assert "X" not in doc["success_model"] and len(doc["success_model"]["inducing"]) == N_INDUCING
    assert doc["success_model"]["fit"]["check_brier"] < doc["success_model"]["fit"]["check_baseline_brier"]
    small = learn_model(grasp, grasp_experiences(60, seed=3), "drawer_handle", max_exact=600)
    assert small.to_json()["success_model"]["kind"] == "exact"


@pytest.mark.slow  # a sparse model of 1,200 experiences
def test_sparse_model_round_trips_and_refuses_corruption(sparse_model):
    doc = json.loads(json.dumps(sparse_model.to_json()))
    again = ExecutionModel.from_json(doc)
    Xs = sparse_model.success_model.Z[:30] + 0.01
    np.testing.assert_array_equal(again.success_model.predict(Xs)[0], sparse_model.success_model.predict(Xs)[0])
    doc["success_model"]["statistics"]["Kmn_y"][0] += 5.0
    with pytest.raises(ModelFormatError) as err:
        ExecutionModel.from_json(doc)
    assert err.value.field == "success_model.train_mean"
    bad = json.loads(json.dumps(sparse_model.to_json()))
    bad["success_model"]["statistics"]["Kmn_Knm"] = "AAAA"
    with pytest.raises(ModelFormatError):
        ExecutionModel.from_json(bad)
    with pytest.raises(ModelFormatError) as err:
        success_model_from_json({"kind": "nystrom"})
    assert err.value.field == "success_model.kind"


@pytest.mark.slow  # a sparse model of 1,200 experiences
def test_sparse_model_samples_verified_parameters_with_f_above_tau(sparse_model):
    ctx = grasp_experiences(1, seed=9)[0]["context"]
    for method in ("guided", "r_plus"):
        result = sparse_model.sample(ctx, sampler_for(method), count=5, seed=1)
        assert all(sparse_model.check(ctx, s.parameters).accepted for s in result)
    assert all(s.success_mean >= 0.5 for s in sparse_model.sample(ctx, count=5, seed=2))


def test_sparse_fit_is_seeded(grasp):
    X = np.random.default_rng(1).uniform(-1, 1, (900, 2))
    y = (X[:, 0] > 0).astype(float)
    a, ia = fit_sparse_success_model(X, y, random_state=4, n_inducing=100, subset=200)
    b, ib = fit_sparse_success_model(X, y, random_state=4, n_inducing=100, subset=200)
    np.testing.assert_array_equal(ia, ib)
    np.testing.assert_array_equal(a.S, b.S)


def test_sparse_statistics_add_up_to_the_whole_batch():
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, (400, 3))
    y = (X.sum(1) > 0).astype(float)
    Z = X[:50]
    whole = SparseSuccessModel(Z, *accumulate(Z, X, y, np.ones(3), 0.5), 400, float(y.sum()), 0.5, np.ones(3), 1e-2, 0.0)
    part = SparseSuccessModel(Z, *accumulate(Z, X[:150], y[:150], np.ones(3), 0.5), 150, float(y[:150].sum()), 0.5, np.ones(3), 1e-2, 0.0)
    both = part.add(X[150:], y[150:])
    np.testing.assert_allclose(both.S, whole.S, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(both.predict(X[:20])[0], whole.predict(X[:20])[0], atol=1e-8)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(5, 60))
def test_counts_of_two_batches_give_the_preconditions_of_all(seed, split):
    spec = load_action("pull")
    records = pull_experiences(80, seed=seed)
    data = parse_experiences(spec, records)
    env = environment(spec, data.context, data.parameters)
    states, modes = ground(spec, env), ground_mode(spec, env)
    try:
        expected = learn_preconditions(spec, states, modes, data.success)
    except Exception as exc:  # some seeds leave a mode without success: the counts must say so too
        with pytest.raises(type(exc)):
            RelationCounts.of(spec, states, modes, data.success).preconditions(spec)
        return
    a = RelationCounts.of(spec, states[:split], modes[:split], data.success[:split])
    b = RelationCounts.of(spec, states[split:], modes[split:], data.success[split:])
    assert a.add(b).preconditions(spec) == expected
    recovered = RelationCounts.from_preconditions(spec, expected)  # documents without counts
    np.testing.assert_array_equal(recovered.counts, a.add(b).counts)


def test_relation_counts_round_trip_and_reject_bad_sums():
    spec = load_action("pull")
    model = learn_model(spec, pull_experiences(60, seed=1))
    doc = model.to_json()
    assert RelationCounts.from_json(spec, doc["relation_counts"]).counts.tolist() == model.relation_counts.counts.tolist()
    mode = spec.modes[0]
    rel = spec.relations[0].name
    doc["relation_counts"][mode]["success_counts"][rel][0] += 1
    with pytest.raises(ModelFormatError) as err:
        ExecutionModel.from_json(doc)
    assert err.value.field == "relation_counts"


def test_counts_that_contradict_the_saved_preconditions_are_refused():
    spec = load_action("pull")
    doc = learn_model(spec, pull_experiences(60, seed=1)).to_json()
    row = doc["relation_counts"]["short"]
    rel = next(r for r in spec.relations if r.name == doc["modes"]["short"]["preconditions"][0]["relation"])
    counts = row["success_counts"][rel.name]
    row["success_counts"][rel.name] = counts[::-1]  # same sum, the literal's value flipped
    with pytest.raises(ModelFormatError) as err:
        ExecutionModel.from_json(doc)
    assert err.value.field == "relation_counts"


def test_update_of_an_exact_model_equals_learning_at_fixed_hyperparameters(grasp):
    old_records, new_records = grasp_experiences(80, seed=5), grasp_experiences(30, seed=6)
    old = learn_model(grasp, old_records, "drawer_handle")
    new = update_model(old, new_records, refit="never", parent="v1")
    full = learn_model(grasp, old_records + new_records, "drawer_handle")
    assert new.preconditions == full.preconditions
    assert new.success_model.kind == "exact" and new.success_model.n_train == 110
    assert new.success_model.constant == old.success_model.constant
    ref = SuccessModel(
        full.success_model.X, full.success_model.y, old.success_model.constant, old.success_model.length_scale, old.success_model.noise, 0.0
    )
    np.testing.assert_allclose(new.success_model.train_mean, ref.train_mean, atol=1e-12)
    assert new.metadata["lineage"]["parent"] == "v1" and new.metadata["update"]["new_experiences"] == 30
    assert old.success_model.n_train == 80  # versions are immutable


@pytest.mark.slow  # a sparse model of 1,200 experiences
def test_update_of_a_sparse_model_adds_to_its_statistics(sparse_model):
    more = grasp_experiences(300, seed=8)
    new = update_model(sparse_model, more, source={"experience_ids": [1, 300]})
    assert new.success_model.kind == "sparse" and new.success_model.n_train == 1500
    np.testing.assert_array_equal(new.success_model.Z, sparse_model.success_model.Z)
    assert not new.metadata["update"]["drift"]
    again = ExecutionModel.from_json(json.loads(json.dumps(new.to_json())))
    assert again.metadata["lineage"]["source"] == {"experience_ids": [1, 300]}


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
def test_update_detects_drift_and_an_exact_model_refits(grasp):
    old = learn_model(grasp, grasp_experiences(120, seed=5), "drawer_handle")
    flipped = [
        {**r, "success": not r["success"], "severity": "failure" if r["success"] else "none"} for r in grasp_experiences(150, seed=7)
    ]
    # flipping every label would leave R with successes outside the old mode; keep R learnable
    report = update_model(old, flipped, refit="never").metadata["update"]
    assert report["drift"] and report["refit_needed"] and not report["refit"]
    refitted = update_model(old, flipped).metadata["update"]
    assert refitted["refit"] and not refitted["refit_needed"]


def test_an_exact_model_that_outgrows_max_exact_turns_sparse(grasp):
    old = learn_model(grasp, grasp_experiences(150, seed=5), "drawer_handle")
    new = update_model(old, grasp_experiences(100, seed=6), max_exact=200, refit="never")
    assert new.success_model.kind == "sparse" and new.success_model.n_train == 250
    assert new.train_modes.shape == (new.success_model.Z.shape[0],)
