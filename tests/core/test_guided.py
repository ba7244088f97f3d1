"""The guided sampler: every sample satisfies R and has F >= tau; seeds repeat; batches do not matter;
samples stay diverse; rejections by F are explained; the learned noise term."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.reasoning.explain import explain
from execplain.reasoning.model import learn_model
from execplain.reasoning.sample import F_BELOW_TAU, OUTRANKED, proposal_spread, sample_parameters
from execplain.reasoning.samplers import sampler_for
from execplain.reasoning.success import NOISE_BOUNDS, SuccessModel, fit_success_model
from execplain.rules.errors import InputError, SamplingError
from execplain.rules.experiences import parse_context
from execplain.rules.relations import environment, features, ground
from tests.conftest import drawer_context, pull_context
from tests.oracle import oracle_accepts
from tests.synthetic import grasp_experiences


def grounded(model, context, parameters: np.ndarray):
    spec = model.spec
    env = environment(spec, parse_context(spec, context), parameters)
    return ground(spec, env), features(spec, env)


@settings(max_examples=25, deadline=None)
@given(
    cx=st.floats(0.5, 1.0),
    cy=st.floats(-0.3, 0.3),
    cz=st.floats(0.3, 1.1),
    length=st.floats(0.2, 0.4),
    tau=st.floats(0.2, 0.9),
    seed=st.integers(0, 2**31),
)
def test_every_guided_grasp_sample_satisfies_r_and_reaches_tau(drawer_model, cx, cy, cz, length, tau, seed):
    ctx = {"handle_min": [cx - 0.01, cy - length / 2, cz - 0.01], "handle_max": [cx + 0.01, cy + length / 2, cz + 0.01]}
    result = sample_parameters(drawer_model, ctx, sampler_for(tau=tau), count=12, seed=seed)
    states, X = grounded(drawer_model, ctx, result.parameters)
    assert result.method == "guided" and result.parameters.shape == (12, 3)
    assert oracle_accepts(drawer_model.spec, drawer_model.literals("default"), states).all()
    mean, _ = drawer_model.success_model.predict(X)
    assert (mean >= tau).all() and np.allclose(mean, result.success_mean)


@settings(max_examples=15, deadline=None)
@given(rx=st.floats(0.0, 0.4), seed=st.integers(0, 2**31))
def test_every_guided_pull_sample_satisfies_its_mode_keeps_c_and_reaches_tau(pull_model, rx, seed):
    ctx = pull_context(rx, 0.37 + rx)  # the data's table: the goal 8 cm from the edge
    try:
        result = sample_parameters(pull_model, ctx, count=6, seed=seed)
    except SamplingError as exc:  # F may be below tau for every duration: then it must say so
        assert F_BELOW_TAU in exc.by_literal
        return
    states, X = grounded(pull_model, ctx, result.parameters)
    assert oracle_accepts(pull_model.spec, pull_model.literals(result.mode), states).all()
    c = grounded(pull_model, ctx, np.zeros((1, 1)))[1][0, :4]
    assert (X[:, :4] == c[None, :]).all()
    assert (pull_model.success_model.predict(X)[0] >= 0.5).all()


def test_same_seed_same_guided_samples_and_another_seed_others(drawer_model):
    a = sample_parameters(drawer_model, drawer_context(), count=30, seed=5)
    b = sample_parameters(drawer_model, drawer_context(), count=30, seed=5)
    c = sample_parameters(drawer_model, drawer_context(), count=30, seed=6)
    assert np.array_equal(a.parameters, b.parameters) and not np.array_equal(a.parameters, c.parameters)


@pytest.mark.parametrize("method", ["guided", "r_plus", "r_minus"])
def test_two_different_batch_sizes_give_the_same_samples(drawer_model, method):
    a = sample_parameters(drawer_model, drawer_context(), sampler_for(method), count=40, seed=3, batch_size=64, trace=True)
    b = sample_parameters(drawer_model, drawer_context(), sampler_for(method), count=40, seed=3, batch_size=1000, trace=True)
    assert np.array_equal(a.parameters, b.parameters)
    assert a.candidates == b.candidates and a.by_literal == b.by_literal
    assert [(r.id, r.reasons) for r in a.rejections] == [(r.id, r.reasons) for r in b.rejections]


def test_pull_batches_do_not_change_guided_samples_either(pull_model):
    ctx = pull_context(0.3, 0.67)
    a = sample_parameters(pull_model, ctx, count=10, seed=1, batch_size=32)
    b = sample_parameters(pull_model, ctx, count=10, seed=1, batch_size=4096)
    assert np.array_equal(a.parameters, b.parameters) and a.candidates == b.candidates


def test_guided_samples_stay_diverse(drawer_model):
    result = sample_parameters(drawer_model, drawer_context(), count=100, seed=2)
    assert len({tuple(row) for row in result.parameters.tolist()}) == 100
    width = np.asarray([p.high - p.low for p in drawer_model.spec.parameters])
    scale = np.minimum(drawer_model.success_model.length_scale, width / 4)  # a flat dimension spreads over its range
    assert (result.parameters.std(axis=0) > 0.1 * scale).all()  # no collapse onto one point


def test_guided_succeeds_where_the_paper_s_sampler_does_not_check_f(drawer_model):
    guided = sample_parameters(drawer_model, drawer_context(), count=300, seed=4)
    r_plus = sample_parameters(drawer_model, drawer_context(), sampler_for("r_plus"), count=300, seed=4)
    assert guided.success_mean.min() >= 0.5 and guided.success_mean.mean() > r_plus.success_mean.mean()


def test_rejections_by_f_are_traced_with_mean_std_and_drivers(drawer_model):
    result = sample_parameters(drawer_model, drawer_context(), count=20, seed=1, trace=True)
    by_f = [r for r in result.rejections if r.success_mean is not None]
    assert by_f and sum(result.by_literal.get(k, 0) for k in (F_BELOW_TAU, OUTRANKED)) >= len(by_f)
    for r in by_f:
        assert r.reasons[0].startswith((F_BELOW_TAU, OUTRANKED)) and not r.violated
        assert r.f_drivers and {n for n, _ in r.f_drivers} <= set(drawer_model.spec.parameter_names)
        assert 0 <= r.success_std < 1


def test_sampling_fails_naming_f_when_nothing_reaches_tau(grasp_spec):
    model = learn_model(grasp_spec, grasp_experiences(40, seed=11), "drawer_handle", noise=1.0)  # a noisy F stays below 1
    with pytest.raises(SamplingError) as err:  # tau within [0, 1] that only the best training points reach
        sample_parameters(
            model, drawer_context(), sampler_for(tau=float(model.success_model.train_mean.max()) * 0.999), count=5, max_rounds=2
        )
    assert F_BELOW_TAU in err.value.by_literal


def test_unknown_method_and_bad_group_size_are_input_errors(drawer_model):
    with pytest.raises(InputError) as err:
        sample_parameters(drawer_model, drawer_context(), sampler_for("r_plusplus"))  # type: ignore[arg-type]
    assert err.value.field == "method"
    with pytest.raises(InputError):
        sample_parameters(drawer_model, drawer_context(), sampler_for(group_size=0))


def test_verify_is_the_older_spelling_of_the_paper_s_methods(drawer_model):
    a = sample_parameters(drawer_model, drawer_context(), sampler_for("r_minus"), count=10, seed=1)
    b = sample_parameters(drawer_model, drawer_context(), sampler_for("r_minus"), count=10, seed=1)
    assert a.method == b.method == "r_minus" and np.array_equal(a.parameters, b.parameters)


def test_explain_says_when_r_accepts_but_f_doubts(drawer_model):
    spec = drawer_model.spec
    ctx = drawer_context()
    rng = np.random.default_rng(0)
    P = rng.uniform([p.low for p in spec.parameters], [p.high for p in spec.parameters], (4000, 3))
    states, X = grounded(drawer_model, ctx, P)
    accepted = oracle_accepts(spec, drawer_model.literals("default"), states)
    low_f = drawer_model.success_model.predict(X)[0] < 0.5
    i = int(np.flatnonzero(accepted & low_f)[0])
    e = explain(drawer_model, ctx, dict(zip(spec.parameter_names, P[i].tolist())))
    assert e.accepted and e.f_doubts and "F doubts it" in e.text and "F below tau" in e.text
    doc = e.to_json()
    assert doc["f_doubts"] is True and doc["success_check"]["meets_tau"] is False and doc["success_check"]["tau"] == 0.5
    ok = explain(drawer_model, ctx, sample_parameters(drawer_model, ctx, count=1, seed=0).samples[0].parameters)
    assert ok.accepted and not ok.f_doubts and "F doubts" not in ok.text


def test_proposal_spread_is_a_fraction_of_the_length_scales_capped_by_the_range(drawer_model):
    sm = drawer_model.success_model
    centres = np.arange(sm.X.shape[0])
    width = np.asarray([p.high - p.low for p in drawer_model.spec.parameters])
    spread = proposal_spread(sm, centres, width, [0, 1, 2])
    assert (spread <= np.minimum(sm.length_scale, width / 4)[None, :] + 1e-12).all()
    assert (spread >= np.minimum(0.25 * sm.length_scale, width / 4)[None, :] - 1e-12).all()


def test_the_noise_term_is_learned_within_its_bounds_and_follows_the_labels():
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (80, 2))
    clean = (np.abs(X[:, 0]) < 0.4).astype(float)
    noisy = np.where(rng.random(80) < 0.25, 1 - clean, clean)
    a, b = fit_success_model(X, clean), fit_success_model(X, noisy)
    assert a.noise_learned and b.noise_learned
    assert NOISE_BOUNDS[0] <= a.noise < b.noise <= NOISE_BOUNDS[1]
    fixed = fit_success_model(X, clean, noise=0.02)
    assert not fixed.noise_learned and fixed.noise == 0.02
    again = SuccessModel.from_json(json.loads(json.dumps(b.to_json())))
    assert again.noise_learned and again.noise == b.noise


def test_learn_model_learns_the_noise_by_default(drawer_model):
    assert drawer_model.success_model.noise_learned
    assert drawer_model.to_json()["success_model"]["noise_learned"] is True
