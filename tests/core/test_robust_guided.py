"""guided's robust ranking (F's worst mean within half a length scale) and F's data range:
the chosen candidate of each group has the best robust score; the score equals F evaluated
directly on its stencil; no sample leaves the range of F's training data; candidates beyond it
are named and explained; the first guided stays reproducible."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import execplain.reasoning.ranking as sample_module
from execplain.reasoning.diagnose import diagnose
from execplain.reasoning.explain import explain
from execplain.reasoning.model import ExecutionModel, learn_model
from execplain.reasoning.ranking import ROBUST_STEP, data_range, robust_score, robust_steps
from execplain.reasoning.ranking import best_of_groups as _best_of_groups
from execplain.reasoning.sample import BEYOND_DATA, F_BELOW_TAU, OUTRANKED, sample_parameters
from execplain.reasoning.samplers import sampler_for
from execplain.reasoning.sparse import SparseSuccessModel, fit_sparse_success_model, success_model_from_json
from execplain.rules.errors import InputError, SamplingError
from execplain.rules.experiences import parse_context
from execplain.rules.relations import environment, features
from tests.conftest import drawer_context, pull_context
from tests.synthetic import grasp_experiences


def feature_rows(model, context, params: np.ndarray) -> np.ndarray:
    spec = model.spec
    return features(spec, environment(spec, parse_context(spec, context), params))


def widths(model) -> np.ndarray:
    return np.asarray([q.high - q.low for q in model.spec.parameters])


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31), step=st.sampled_from([0.0, 0.25, ROBUST_STEP, 1.0]))
def test_the_robust_score_is_fs_worst_clipped_mean_on_its_stencil_less_the_std_bound(drawer_model, seed, step):
    sm = drawer_model.success_model
    dims = list(drawer_model.spec.parameter_dims)
    steps = robust_steps(sm, widths(drawer_model), dims, step)
    rng = np.random.default_rng(seed)
    x = sm.X[rng.integers(0, sm.X.shape[0], 9)] + rng.normal(0, 0.03, (9, sm.X.shape[1]))
    mean, score = robust_score(sm, x, steps)
    worst = np.minimum(sm.predict_mean(x), 1.0)
    for j in np.flatnonzero(steps):
        for sign in (-1.0, 1.0):
            moved = x.copy()
            moved[:, j] += sign * steps[j]
            worst = np.minimum(worst, np.minimum(sm.predict_mean(moved), 1.0))
    _, std_ub = sm.screen(x)
    assert np.allclose(mean, sm.predict_mean(x), atol=1e-4)  # screened in float32
    assert np.allclose(score, worst - std_ub, atol=1e-4)
    assert (steps[dims] <= widths(drawer_model) / 4 + 1e-12).all() and (step > 0) == bool(np.count_nonzero(steps))


def test_robust_steps_are_half_a_length_scale_capped_at_a_quarter_of_the_range(drawer_model, paper_pull_model):
    for model in (drawer_model, paper_pull_model):
        sm, dims = model.success_model, list(model.spec.parameter_dims)
        steps = robust_steps(sm, widths(model), dims, ROBUST_STEP)
        assert np.allclose(steps[dims], np.minimum(ROBUST_STEP * sm.length_scale[dims], widths(model) / 4))
        others = [j for j in range(sm.X.shape[1]) if j not in dims]
        assert (steps[others] == 0).all()  # a constrained action's constraints are not perturbed


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31), tau=st.floats(0.3, 0.9))
def test_each_chosen_candidate_has_the_best_robust_score_of_its_group(drawer_model, seed, tau):
    sm = drawer_model.success_model
    steps, box = drawer_model.plan.robust_steps(ROBUST_STEP), drawer_model.plan.data_box  # kept to the range the robot tried
    res = sample_parameters(drawer_model, drawer_context(), sampler_for(tau=tau, group_size=16), count=6, seed=seed, trace=True)
    rejected = {r.id: r for r in res.rejections}
    chosen = sorted(set(range(res.candidates)) - set(rejected))
    assert len(chosen) == 6
    for cid, row in zip(chosen, res.parameters):
        group = [rejected[i] for i in range(cid // 16 * 16, cid // 16 * 16 + 16) if i in rejected]
        rivals = [r for r in group if r.reasons[0].startswith(OUTRANKED)]
        if not rivals:
            continue
        x = feature_rows(drawer_model, drawer_context(), np.vstack([row] + [list(r.parameters.values()) for r in rivals]))
        _, score = robust_score(sm, x, steps, box)
        assert score[0] >= score[1:].max() - 1e-6


@settings(max_examples=20, deadline=None)
@given(cx=st.floats(0.5, 1.0), cy=st.floats(-0.3, 0.3), length=st.floats(0.2, 0.4), seed=st.integers(0, 2**31))
def test_no_guided_sample_leaves_fs_training_data_but_the_first_guided_may(drawer_model, cx, cy, length, seed):
    ctx = {"handle_min": [cx - 0.01, cy - length / 2, 0.69], "handle_max": [cx + 0.01, cy + length / 2, 0.71]}
    lo, hi = data_range(drawer_model.success_model, list(drawer_model.spec.parameter_dims), widths(drawer_model))
    res = sample_parameters(drawer_model, ctx, count=20, seed=seed, trace=True)
    assert ((res.parameters >= lo) & (res.parameters <= hi)).all()
    for r in res.rejections:  # beyond the data: named per parameter and side, and only there
        p = np.asarray(list(r.parameters.values()))
        names = drawer_model.spec.parameter_names
        want = [f"{n} below {BEYOND_DATA}" for n, v, a in zip(names, p, lo) if v < a and not any("bound" in x for x in r.reasons)]
        want += [f"{n} above {BEYOND_DATA}" for n, v, b in zip(names, p, hi) if v > b and not any("bound" in x for x in r.reasons)]
        assert [x for x in r.reasons if x.endswith(BEYOND_DATA)] == want


@pytest.mark.parametrize("seed", [4, 9])
def test_by_literal_is_the_traced_reasons_counted(drawer_model, seed):
    res = sample_parameters(drawer_model, drawer_context(), count=10, seed=seed, trace=True)
    assert len(res.rejections) == res.rejected  # all traced
    folded = Counter(
        F_BELOW_TAU if r.startswith(F_BELOW_TAU) else OUTRANKED if r.startswith(OUTRANKED) else r
        for rej in res.rejections
        for r in rej.reasons
    )
    assert folded == Counter(res.by_literal)
    assert any(k.endswith(BEYOND_DATA) for k in folded)  # the data range did reject some here


def test_the_first_guided_is_one_call_away_and_draws_the_same_candidates(drawer_model):
    first = sample_parameters(drawer_model, drawer_context(), sampler_for(robust_step=0.0, within_data=False), count=30, seed=2, trace=True)
    robust = sample_parameters(drawer_model, drawer_context(), count=30, seed=2, trace=True)
    assert first.parameters.tolist() != robust.parameters.tolist()
    assert not any(k.endswith(BEYOND_DATA) for k in first.by_literal)
    # the same candidate ids carry the same parameters: the ranking and the data range only choose among them
    a, b = {r.id: r.parameters for r in first.rejections}, {r.id: r.parameters for r in robust.rejections}
    shared = set(a) & set(b)
    assert len(shared) > 100 and all(a[i] == b[i] for i in shared)


def test_a_parameter_the_data_never_varied_is_held_to_the_value_the_robot_tried(grasp_spec):
    records = grasp_experiences(60, seed=4)
    for r in records:
        r["parameters"]["dz"] = 0.0  # the robot never varied dz
    model = learn_model(grasp_spec, records, "drawer_handle")
    lo, hi = data_range(model.success_model, list(model.spec.parameter_dims), widths(model))
    assert lo[2] == 0.0 and hi[2] == 0.0 and np.isfinite(lo).all() and np.isfinite(hi).all()
    res = sample_parameters(model, drawer_context(), count=5, seed=0, trace=True)
    assert res.parameters.shape == (5, 3) and np.all(res.parameters[:, 2] == 0.0)


def test_a_parameter_the_data_varied_little_is_held_to_its_narrow_range(grasp_spec):
    records = grasp_experiences(60, seed=4)
    rng = np.random.default_rng(1)
    for r in records:
        r["parameters"]["dz"] = float(rng.uniform(-0.016, 0.017))  # the panda teacher's narrow dz
    model = learn_model(grasp_spec, records, "drawer_handle")
    lo, hi = data_range(model.success_model, list(model.spec.parameter_dims))
    res = sample_parameters(model, drawer_context(), count=40, seed=0, trace=True)
    assert ((res.parameters >= lo - 1e-12) & (res.parameters <= hi + 1e-12)).all()
    assert hi[2] - lo[2] < 0.034


def test_a_sparse_fs_data_range_covers_every_experience_and_grows_with_updates(grasp_spec):
    rng = np.random.default_rng(0)
    X = rng.uniform(-0.3, 0.1, (900, 3))
    y = (np.abs(X[:, 0] + 0.15) < 0.06).astype(float)
    sm, inducing = fit_sparse_success_model(X, y, n_inducing=40, subset=200)
    low, high = sm.data_bounds()
    assert np.array_equal(low, X.min(0)) and np.array_equal(high, X.max(0))
    assert (sm.Z.min(0) >= low).all() and (sm.Z.min(0) > low).any()  # the inducing points alone would be narrower
    wider = sm.add(np.array([[0.35, 0.0, -0.39]]), np.array([0.0]))
    assert wider.data_bounds()[1][0] == 0.35 and wider.data_bounds()[0][2] == -0.39
    again = success_model_from_json(wider.to_json())
    assert isinstance(again, SparseSuccessModel) and all(np.array_equal(u, v) for u, v in zip(again.data_bounds(), wider.data_bounds()))
    old = wider.to_json()
    old.pop("data_range")  # a file written before the range was recorded: no range, so nothing is range-checked
    assert success_model_from_json(old).data_bounds() is None
    assert data_range(success_model_from_json(old), [0, 1, 2], np.full(3, 0.8)) is None
    bad = dict(wider.to_json(), data_range={"low": [0, 0, 0], "high": [-1, 0, 0]})
    with pytest.raises(Exception) as err:
        success_model_from_json(bad)
    assert "data_range" in str(err.value)


def test_a_pull_at_a_distance_beyond_the_data_is_not_refused_for_its_constraints(pull_model):
    far = pull_context(0.45, 0.82)  # beyond every training distance
    try:
        res = sample_parameters(pull_model, far, count=3, seed=0, trace=True)
        by_literal = res.by_literal
    except SamplingError as exc:
        by_literal = exc.by_literal
    assert all(k.startswith("duration") for k in by_literal if k.endswith(BEYOND_DATA))


def test_the_guided_options_with_r_plus_or_r_minus_are_input_errors_naming_them(drawer_model):
    for method in ("r_plus", "r_minus"):
        for options, field in (({"robust_step": 0.0}, "robust_step"), ({"within_data": False}, "within_data")):
            with pytest.raises(InputError) as err:
                sample_parameters(drawer_model, drawer_context(), sampler_for(method, **options), count=3, seed=1)
            assert err.value.field == field and "guided only" in str(err.value)
        res = sample_parameters(drawer_model, drawer_context(), sampler_for(method), count=15, seed=1)
        assert (res.robust_step, res.within_data) == (None, None) and not any(k.endswith(BEYOND_DATA) for k in res.by_literal)


def test_guided_pull_samples_stay_within_the_data_for_their_free_duration(paper_pull_model):
    pull_model = paper_pull_model  # the paper's features: the duration is F's own input
    lo, hi = data_range(pull_model.success_model, list(pull_model.spec.parameter_dims), widths(pull_model))
    res = sample_parameters(pull_model, pull_context(0.2, 0.57), count=8, seed=0)
    assert ((res.parameters >= lo) & (res.parameters <= hi)).all()


@pytest.mark.parametrize("step", [-0.1, 11, float("nan"), "half", True])
def test_a_bad_robust_step_is_an_input_error_naming_it(drawer_model, step):
    with pytest.raises(InputError) as err:
        sample_parameters(drawer_model, drawer_context(), sampler_for(robust_step=step))
    assert err.value.field == "robust_step"


@pytest.mark.parametrize("flag", ["no", 0, 1.0])
def test_a_bad_within_data_is_an_input_error_naming_it(drawer_model, flag):
    with pytest.raises(InputError) as err:
        sample_parameters(drawer_model, drawer_context(), sampler_for(within_data=flag))
    assert err.value.field == "within_data"


def test_explain_notes_parameters_beyond_fs_training_data(drawer_model):
    lo, hi = data_range(drawer_model.success_model, list(drawer_model.spec.parameter_dims), widths(drawer_model))
    spec = drawer_model.spec
    inside = {n: float((a + b) / 2) for n, a, b in zip(spec.parameter_names, lo, hi)}
    assert "the range the robot tried" not in explain(drawer_model, drawer_context(), inside).text
    name, low = spec.parameter_names[0], spec.parameters[0].low
    if lo[0] - 0.01 < low:
        pytest.skip("the data reach the lower bound")
    text = explain(drawer_model, drawer_context(), {**inside, name: float(lo[0] - 0.01)}).text
    assert f"{name} = " in text and "outside the range the robot tried" in text and "guided by default does not sample there" in text


@pytest.mark.parametrize("bound_from", [0, 10**12])  # the bounded path, and one stencil for every candidate
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), tau=st.floats(0.0, 0.95), spread=st.floats(0.005, 0.2), size=st.sampled_from([1, 3, 16]))
def test_the_bounded_ranking_picks_the_winners_of_scoring_every_candidate(drawer_model, bound_from, seed, tau, spread, size):
    sample_module.BOUND_KERNEL_TERMS, saved = bound_from, sample_module.BOUND_KERNEL_TERMS

    sm = drawer_model.success_model
    steps, box = drawer_model.plan.robust_steps(ROBUST_STEP), drawer_model.plan.data_box
    rng = np.random.default_rng(seed)
    groups = 12
    x = sm.X[rng.integers(0, sm.X.shape[0], groups * size)] + rng.normal(0, spread, (groups * size, sm.X.shape[1]))
    ok = rng.random(groups * size) < 0.8
    try:
        chosen, below, outranked = _best_of_groups(sm, x, ok, tau, groups, size, steps, box)
    finally:
        sample_module.BOUND_KERNEL_TERMS = saved
    mean, score = robust_score(sm, x, steps, box)  # the reference: every candidate scored
    full = np.where(ok, np.where(mean >= tau, score, -1e9 + mean), -np.inf).reshape(groups, size)
    for g in range(groups):
        rows = np.arange(g * size, (g + 1) * size)
        if not ok[rows].any():
            assert not chosen[rows].any()
            continue
        winner = rows[int(np.argmax(full[g]))]
        exact = float(np.clip(sm.predict_mean(x[winner : winner + 1]), 0, 1)[0])
        assert chosen[rows].sum() == (exact >= tau) and (exact < tau or chosen[winner])
        assert not (chosen & (below | outranked)).any() and ((chosen | below | outranked) == ok).all()


def test_fixes_and_corrections_outside_fs_data_say_so():
    model = ExecutionModel.from_json(json.loads(Path("service/seed_data/models/drawer_handle.json").read_text()))
    ctx = {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}
    lo, hi = data_range(model.success_model, [0, 1, 2], widths(model))
    executed = {"dx": float(lo[0]) - 0.006, "dy": 0.0, "dz": -0.07}  # dx just in front of every training grasp, dz below the handle
    e = explain(model, ctx, executed)
    assert [o["parameter"] for o in e.to_json()["outside_data"]][:1] == ["dx"]
    fix = next(line for line in e.text.splitlines() if line.startswith("Fix:"))
    assert e.counterfactual is not None and e.counterfactual.parameters["dx"] == executed["dx"]  # R's fix moves dz only
    assert "outside the range the robot tried (dx): guided would not sample it" in fix
    d = diagnose(model, ctx, executed, outcome={"success": False, "severity": "failure"})
    line = next(line for line in d.text.splitlines() if line.startswith("Correction:"))
    assert d.correction is not None and ("outside the range the robot tried (dx)" in line) == (d.correction.parameters["dx"] < lo[0])
    inside = explain(model, ctx, {"dx": float((lo[0] + hi[0]) / 2), "dy": 0.0, "dz": 0.0})
    assert inside.to_json()["outside_data"] == [] and "the range the robot tried" not in inside.text
