"""The protocol's seeding, perception model and training sampler (no physics)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.rules.errors import InputError
from execplain.rules.spec import load_action
from execplain.sim.perception import HandlePerception
from execplain.sim.protocol import episode_seed, make_trial, prepare_scene, training_parameters
from execplain.sim.scenarios import SCENARIO_NAMES as SCENARIOS
from execplain.sim.scenarios import scenario as scenario_entry
from execplain.sim.scenes import PULL_DISTANCES, HandleScene, PullScene


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_a_trial_depends_only_on_seed_phase_and_index(scenario: str) -> None:
    forward = [make_trial(scenario, 4, "train", i, world="floating") for i in range(6)]
    backward = [make_trial(scenario, 4, "train", i, world="floating") for i in reversed(range(6))][::-1]
    assert forward == backward


def test_episode_seeds_differ_across_phases_and_indices() -> None:
    seeds = {episode_seed(0, phase, i) for phase in ("train", "eval", "before", "r_minus", "r_plus", "sample") for i in range(50)}
    assert len(seeds) == 300


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_the_three_methods_are_evaluated_on_the_same_fresh_scenes(scenario: str) -> None:
    scenes = {m: make_trial(scenario, 0, m, 3, scene_phase="eval", world="floating").scene for m in ("before", "r_minus", "r_plus")}
    assert scenes["before"] == scenes["r_minus"] == scenes["r_plus"]
    assert scenes["before"] != make_trial(scenario, 0, "train", 3, world="floating").scene


@given(seed=st.integers(0, 2**31), index=st.integers(0, 1000), kind=st.sampled_from(["drawer_handle", "fridge_handle"]))
@settings(max_examples=60, deadline=None)
def test_the_handle_estimate_lies_deeper_than_the_true_handle(seed: int, index: int, kind: str) -> None:
    scene, ctx = prepare_scene(kind, seed, "train", index, world="floating")
    assert isinstance(scene, HandleScene)
    lo, hi = np.asarray(ctx["handle_min"]), np.asarray(ctx["handle_max"])
    true_lo, true_hi = (np.asarray(v) for v in scene.handle_box())
    detector = HandlePerception()
    bias = (lo + hi)[0] / 2 - (true_lo + true_hi)[0] / 2
    # the detector's depth bias, within five standard deviations of its centre noise
    assert detector.depth_bias_low - 5 * detector.center_noise < bias < detector.depth_bias_high + 5 * detector.center_noise
    assert np.all(lo[1:] < true_lo[1:]) and np.all(hi[1:] > true_hi[1:])  # a loose box


@given(seed=st.integers(0, 2**31), index=st.integers(0, 1000))
@settings(max_examples=60, deadline=None)
def test_pull_contexts_keep_object_and_goal_on_one_line(seed: int, index: int) -> None:
    scene, ctx = prepare_scene("pull_cup", seed, "train", index, world="floating")
    assert isinstance(scene, PullScene)
    o, g = ctx["object_position"], ctx["goal_position"]
    assert o[1] == g[1] and o[2] == g[2]
    assert round(o[0] - g[0], 4) in {round(d, 4) for d in PULL_DISTANCES}
    assert ctx["edge_distance"] == pytest.approx(o[0] - scene.edge_x, abs=1e-4)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_training_parameters_are_inside_the_spec_bounds(scenario: str) -> None:
    spec = load_action(scenario_entry(scenario).action)
    for i in range(200):
        _, ctx = prepare_scene(scenario, 1, "train", i, world="floating")
        params = training_parameters(scenario, ctx, np.random.default_rng(i))
        for q in spec.parameters:
            assert q.low <= params[q.name] <= q.high


def test_the_experience_holds_estimates_only() -> None:
    trial = make_trial("drawer_handle", 0, "train", 0, world="floating")
    assert set(trial.context) == {"handle_min", "handle_max"}
    assert trial.context["handle_min"] != list(trial.scene.handle_box()[0])


def test_unknown_scenarios_are_rejected() -> None:
    with pytest.raises(InputError, match="unknown scenario") as err:
        prepare_scene("sofa", 0, "train", 0)
    assert err.value.field == "scenario"
