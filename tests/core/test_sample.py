"""Algorithm 2: R+ samples satisfy their mode's preconditions, constraints are kept, seeds repeat."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.reasoning.model import learn_model
from execplain.reasoning.sample import sample_parameters
from execplain.reasoning.samplers import sampler_for
from execplain.rules.errors import InputError, ModeNotLearnedError, SamplingError
from execplain.rules.experiences import parse_context
from execplain.rules.relations import environment, features, ground
from tests.conftest import drawer_context, pull_context
from tests.oracle import oracle_accepts
from tests.synthetic import grasp_experiences, pull_experiences


def grounded(model, context, samples):
    spec = model.spec
    P = np.asarray([[s.parameters[n] for n in spec.parameter_names] for s in samples])
    env = environment(spec, parse_context(spec, context), P)
    return ground(spec, env), features(spec, env)


@settings(max_examples=25, deadline=None)
@given(cx=st.floats(0.5, 1.0), cy=st.floats(-0.3, 0.3), cz=st.floats(0.3, 1.1), length=st.floats(0.2, 0.4), seed=st.integers(0, 2**31))
def test_every_r_plus_grasp_sample_satisfies_the_preconditions(drawer_model, cx, cy, cz, length, seed):
    ctx = {"handle_min": [cx - 0.01, cy - length / 2, cz - 0.01], "handle_max": [cx + 0.01, cy + length / 2, cz + 0.01]}
    samples = drawer_model.sample(ctx, sampler_for("r_plus"), count=20, seed=seed)
    states, _ = grounded(drawer_model, ctx, samples)
    assert len(samples) == 20 and oracle_accepts(drawer_model.spec, drawer_model.literals("default"), states).all()


@settings(max_examples=25, deadline=None)
@given(rx=st.one_of(st.just(0.0), st.floats(0.0, 0.4)), edge=st.floats(0.3, 0.8), seed=st.integers(0, 2**31))
def test_every_r_plus_pull_sample_satisfies_its_mode_and_keeps_the_constraints(pull_model, rx, edge, seed):
    ctx = pull_context(rx, edge)
    result = sample_parameters(pull_model, ctx, sampler_for("r_plus"), count=10, seed=seed)
    states, X = grounded(pull_model, ctx, result.samples)
    assert oracle_accepts(pull_model.spec, pull_model.literals(result.mode), states).all()
    c = features(pull_model.spec, environment(pull_model.spec, parse_context(pull_model.spec, ctx), np.zeros((1, 1))))[0, :4]
    assert (X[:, :4] == c[None, :]).all()  # constrained dimensions fixed exactly to c
    distance = np.hypot(ctx["object_position"][0] - ctx["goal_position"][0], 0)  # as the context holds it: 0.6 - 0.45 < 0.15
    assert result.mode == ("short" if distance < 0.15 else "long")


def test_same_seed_same_samples(drawer_model):
    a = drawer_model.sample(drawer_context(), count=30, seed=5)
    b = drawer_model.sample(drawer_context(), count=30, seed=5)
    c = drawer_model.sample(drawer_context(), count=30, seed=6)
    assert [s.parameters for s in a] == [s.parameters for s in b] != [s.parameters for s in c]


@settings(max_examples=10, deadline=None)
@given(
    small=st.integers(1, 80),
    large=st.integers(81, 2000),
    seed=st.integers(0, 2**31),
    method=st.sampled_from(["guided", "r_plus", "r_minus"]),
)
def test_batch_size_does_not_change_the_samples(drawer_model, small, large, seed, method):
    a = sample_parameters(
        drawer_model, drawer_context(), sampler_for(method), count=40, seed=seed, batch_size=small, max_rounds=800, trace=True
    )
    b = sample_parameters(drawer_model, drawer_context(), sampler_for(method), count=40, seed=seed, batch_size=large, trace=True)
    assert a.parameters.tolist() == b.parameters.tolist()
    assert a.candidates == b.candidates and a.by_literal == b.by_literal
    assert [(r.id, r.parameters, r.reasons, r.violated) for r in a.rejections] == [
        (r.id, r.parameters, r.reasons, r.violated) for r in b.rejections
    ]
    # F's traced mean and std come from BLAS products over differently sized subsets: equal to rounding
    fa = np.array([(r.success_mean, r.success_std) for r in a.rejections if r.success_mean is not None])
    fb = np.array([(r.success_mean, r.success_std) for r in b.rejections if r.success_mean is not None])
    assert fa.shape == fb.shape and np.allclose(fa, fb, rtol=0, atol=1e-9)


def test_samples_spread_instead_of_replaying_training_points(drawer_model):
    samples = drawer_model.sample(drawer_context(), count=200, seed=1)
    P = np.asarray([[s.parameters[n] for n in ("dx", "dy", "dz")] for s in samples])
    train = drawer_model.success_model.X
    nearest = np.min(np.linalg.norm(P[:, None, :] - train[None, :, :], axis=2), axis=1)
    assert np.median(nearest) > 1e-3 and len({tuple(p) for p in P.round(6)}) == 200
    assert drawer_model.success_model.train_std.min() > 1e-3


def test_samples_report_mode_and_predicted_success(pull_model):
    samples = pull_model.sample(pull_context(0.3), count=5, seed=2)
    mean, std = pull_model.predict(pull_context(0.3), [s.parameters for s in samples])
    assert all(s.mode == "long" for s in samples)
    assert np.allclose(mean, [s.success_mean for s in samples]) and np.allclose(std, [s.success_std for s in samples])


def test_r_minus_accepts_without_verification(drawer_model):
    rplus = sample_parameters(drawer_model, drawer_context(), count=300, seed=4)
    rminus = sample_parameters(drawer_model, drawer_context(), sampler_for("r_minus"), count=300, seed=4)
    states, _ = grounded(drawer_model, drawer_context(), rminus.samples)
    assert rplus.rejected > 0
    assert all("bound" in k for k in rminus.by_literal)  # R- rejects only out-of-bounds parameters
    assert not oracle_accepts(drawer_model.spec, drawer_model.literals("default"), states).all()


def test_rejection_summary_counts_literals(drawer_model):
    result = sample_parameters(drawer_model, drawer_context(), count=100, seed=9, trace=True)
    assert result.candidates == 100 + result.rejected
    assert len(result.rejections) == result.rejected
    assert sum(result.by_literal.values()) >= result.rejected
    for r in result.rejections:
        assert r.reasons and 0 <= r.id < result.candidates


def test_impossible_sampling_names_the_rejecting_literal(drawer_model):
    # the gripper's bounds make every offset in front of a 2 m deep box impossible to reach
    ctx = {"handle_min": [0.0, -0.15, 0.69], "handle_max": [2.0, 0.15, 0.71]}
    with pytest.raises(SamplingError) as err:
        sample_parameters(drawer_model, ctx, count=1, seed=0, max_rounds=3, batch_size=128)
    assert "in_front_of_x" in str(err.value) and err.value.by_literal


def test_tau_above_all_predictions_is_a_clear_error(grasp_spec):
    model = learn_model(grasp_spec, grasp_experiences(40, seed=11), "drawer_handle", noise=1.0)  # a noisy F stays below 1
    top = float(model.success_model.train_mean.max())
    assert top < 0.99
    with pytest.raises(SamplingError, match=f"above tau=0.99 .highest is {top:.3f}"):
        sample_parameters(model, drawer_context(), sampler_for("r_plus", tau=0.99))


def test_guided_asks_no_more_of_a_sample_than_f_grants_the_robots_best_execution(grasp_spec):
    model = learn_model(grasp_spec, grasp_experiences(40, seed=11), "drawer_handle", noise=1.0)  # a noisy F stays below 1
    top = float(model.success_model.train_mean.max())
    res = sample_parameters(model, drawer_context(), sampler_for(tau=0.99), count=5, seed=0)
    assert res.success_mean is not None and (res.success_mean >= top - 1e-6).all()


def test_bad_count_and_context(drawer_model):
    with pytest.raises(InputError, match="count"):
        sample_parameters(drawer_model, drawer_context(), count=0)
    with pytest.raises(InputError, match="handle_max"):
        sample_parameters(drawer_model, {"handle_min": [0, 0, 0]})
    with pytest.raises(InputError, match="3 numbers"):
        sample_parameters(drawer_model, {"handle_min": [0, 0], "handle_max": [1, 1, 1]})
    with pytest.raises(InputError, match="finite"):
        sample_parameters(drawer_model, {"handle_min": [0, float("nan"), 0], "handle_max": [1, 1, 1]})


def test_unlearned_mode_cannot_be_sampled(pull_spec):
    model = learn_model(pull_spec, [e for e in pull_experiences(80, seed=2) if e["context"]["object_position"][0] < 0.6])
    with pytest.raises(ModeNotLearnedError, match="long"):
        model.sample(pull_context(0.3))
