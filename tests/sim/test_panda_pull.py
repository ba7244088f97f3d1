"""Pulls in the panda world: the object stays where the pull put it, leaves the table only when
the pull itself carried it over the edge, and an object's mass and friction reach where it ends."""

from __future__ import annotations

import numpy as np
import pytest

from execplain.sim.executors import PULL_SPEED
from execplain.sim.panda.episodes import execute_panda, fits_open_hand
from execplain.sim.panda.perception import ObservedScene, observe
from execplain.sim.panda.world import panda_scene
from execplain.sim.protocol import make_trial, run_trial
from execplain.sim.scenarios import scenario as get_scenario
from execplain.sim.scenes import PullScene

LEFT = "the object left the table"


def observed(scenario: str, index: int) -> ObservedScene:
    scene = get_scenario(scenario).sample_scene(np.random.default_rng(index))
    pscene = panda_scene(scene, np.random.SeedSequence([index, 2]))
    return ObservedScene(pscene, observe(pscene))


def pull_scene(obs: ObservedScene) -> PullScene:
    scene = obs.scene.scene
    assert isinstance(scene, PullScene)
    return scene


def test_an_object_fits_the_open_hand_only_with_room_for_the_detection_error() -> None:
    assert fits_open_hand(0.02, 0.01)
    assert not fits_open_hand(0.035, 0.01)  # the paper's 7 cm cup in 7.2 cm between the open pads: hooked
    assert not fits_open_hand(0.045, 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("what", ["none", "optimal"])
def test_a_pull_of_no_time_or_of_the_optimal_duration_never_leaves_the_table(what: str) -> None:
    for index in range(30):
        obs = observed("pull_cup", index)
        duration = 0.0 if what == "none" else pull_scene(obs).distance / PULL_SPEED
        ep = execute_panda(obs, {"duration": duration})
        assert ep.diagnostics["reason"] != LEFT, (index, duration, ep.diagnostics)


@pytest.mark.slow
def test_a_pull_well_past_the_edge_always_leaves_the_table() -> None:
    for index in range(10):
        obs = observed("pull_cup", index)
        scene = pull_scene(obs)
        duration = (scene.edge_distance + 0.10) / PULL_SPEED  # the centre 10 cm past the edge
        ep = execute_panda(obs, {"duration": duration})
        assert ep.severity == "severe" and ep.diagnostics["reason"] == LEFT, (index, ep.diagnostics["reason"])


def test_a_pull_reports_the_objects_displacement_during_and_after_it() -> None:
    obs = next(o for o in (observed("pull_cup", i) for i in range(30)) if pull_scene(o).distance >= 0.1)
    d = execute_panda(obs, {"duration": 0.1 / PULL_SPEED}).diagnostics
    initial, after, final = (np.asarray(d[k]) for k in ("object_initial", "object_after_pull", "object_final"))
    np.testing.assert_allclose(d["pull_displacement_m"], after - initial, atol=2e-5)
    np.testing.assert_allclose(d["release_displacement_m"], final - after, atol=2e-5)
    assert -0.11 < d["pull_displacement_m"][0] < -0.05  # pulled towards the robot by about the hand's 10 cm
    assert np.linalg.norm(d["release_displacement_m"]) < 0.01  # letting go leaves it where it was


@pytest.mark.slow
def test_training_pulls_leave_the_table_only_when_the_pull_carried_the_object_to_the_edge() -> None:
    for scenario in ("pull_cup", "pull_bowl"):
        for i in range(40):
            ep = run_trial(make_trial(scenario, 0, "train", i, world="panda"))
            d = ep.diagnostics
            if d["reason"] == LEFT:
                scene = pull_scene(make_trial(scenario, 0, "train", i, world="panda").scene)
                assert d["object_after_pull"][0] - scene.edge_x < 0.02, (scenario, i, d)
            else:
                assert np.linalg.norm(d["release_displacement_m"]) < 0.02, (scenario, i, d)


@pytest.mark.slow
def test_a_heavier_object_on_a_grippier_table_holds_the_compliant_hand_back_further() -> None:
    # the mug (0.32 kg, friction 0.55) resists a pull with about 1.7 N, the bowl (0.22 kg, 0.3) with 0.65 N
    lags = []
    for index in range(6):
        ends = {}
        for name in ("pull_mug", "pull_bowl"):
            obs = observed(name, index)
            ends[name] = execute_panda(obs, {"duration": 1.0}).diagnostics["pull_displacement_m"][0]
        lags.append(ends["pull_mug"] - ends["pull_bowl"])
    assert np.median(lags) > 0.002, lags  # the mug travels millimetres less on the same pull
