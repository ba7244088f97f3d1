"""Episodes of the panda world: the teacher's labels for reached, missed, unreachable and
severe executions, and episodes that do not depend on the ones before them."""

from __future__ import annotations

import numpy as np
import pytest

from execplain.sim.panda.episodes import execute_panda
from execplain.sim.panda.perception import ObservedScene, observe
from execplain.sim.panda.world import PandaWorld, panda_scene
from execplain.sim.scenarios import scenario as get_scenario
from execplain.sim.scenes import HandleScene, PullScene


def observed(scenario: str, index: int = 0) -> ObservedScene:
    scene = get_scenario(scenario).sample_scene(np.random.default_rng(index))
    pscene = panda_scene(scene, np.random.SeedSequence([index, 2]))
    return ObservedScene(pscene, observe(pscene))


def at_true_bar(obs: ObservedScene, offset: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> dict[str, float]:
    """Parameters that put the grasp frame `offset` from the true bar centre."""
    ctx = obs.observation.context
    center = (np.asarray(ctx["handle_min"]) + np.asarray(ctx["handle_max"])) / 2
    scene = obs.scene.scene
    assert isinstance(scene, HandleScene)
    d = np.asarray(scene.handle_center) + np.asarray(offset) - center
    return {"dx": float(d[0]), "dy": float(d[1]), "dz": float(d[2])}


@pytest.mark.parametrize("scenario", ["drawer_handle", "fridge_handle"])
def test_a_grasp_at_the_bar_opens_the_furniture(scenario: str) -> None:
    obs = observed(scenario)
    ep = execute_panda(obs, at_true_bar(obs))
    assert ep.success and ep.severity == "none", ep.diagnostics["reason"]
    assert ep.diagnostics["handle_travel"] > 0.04
    assert ep.diagnostics["ik_error_m"] < 0.01


def test_a_grasp_far_beyond_the_reach_is_an_unreachable_failure() -> None:
    obs = observed("drawer_handle")
    ep = execute_panda(obs, at_true_bar(obs, (0.0, 0.0, 0.9)))
    assert not ep.success and ep.severity == "failure"
    assert ep.diagnostics["reason"].startswith("unreachable")
    assert ep.diagnostics["ik_error_m"] > 0.01
    assert ep.diagnostics["steps"] == 0  # an unreachable plan is not executed


@pytest.mark.parametrize(("scenario", "index"), [("drawer_handle", 3), ("fridge_handle", 0)])
def test_driving_past_the_bar_into_the_front_is_severe(scenario: str, index: int) -> None:
    obs = observed(scenario, index)
    ep = execute_panda(obs, at_true_bar(obs, (0.10, 0.0, 0.0)))
    assert ep.severity == "severe", ep.diagnostics["reason"]
    assert ep.diagnostics["contacts"], "the links that hit the furniture are named"
    assert max(c["peak_force_n"] for c in ep.diagnostics["contacts"]) > 25.0


def test_an_episode_reports_the_perception_error_and_contacts() -> None:
    obs = observed("drawer_handle")
    ep = execute_panda(obs, at_true_bar(obs))
    d = ep.diagnostics
    assert len(d["estimate_error_m"]) == 3 and max(abs(v) for v in d["estimate_error_m"]) < 0.05
    assert {"ik_error_m", "contacts", "reason", "world"} <= set(d)
    assert "handle_min" in ep.experience["context"] and ep.experience["source"] == "sim"


@pytest.mark.parametrize("scenario", ["pull_cup", "pull_mug"])  # a grasp, and a hook behind an object wider than the hand
def test_pulling_at_the_goal_for_no_time_succeeds_and_too_long_drops_it(scenario: str) -> None:
    for index in range(20):
        obs = observed(scenario, index)
        scene = obs.scene.scene
        assert isinstance(scene, PullScene)
        if scene.distance == 0.0:
            break
    assert execute_panda(obs, {"duration": 0.0}).success
    ep = execute_panda(obs, {"duration": 2.0})  # 20 cm: the goal is 7 cm from the edge
    assert ep.severity == "severe", ep.diagnostics["reason"]


def test_an_episode_does_not_depend_on_the_episodes_before_it() -> None:
    first = observed("fridge_handle", 3)
    params = at_true_bar(first, (-0.01, 0.0, 0.02))
    fresh = execute_panda(first, params)
    execute_panda(observed("pull_cup", 1), {"duration": 1.0})
    execute_panda(observed("drawer_handle", 2), {"dx": 0.0, "dy": 0.0, "dz": 0.0})
    again = execute_panda(first, params)
    strip = lambda d: {k: v for k, v in d.items() if k != "cpu_s"}
    assert again.experience == fresh.experience
    assert strip(again.diagnostics) == strip(fresh.diagnostics)


def test_the_world_loads_the_arm_once_per_process() -> None:
    assert PandaWorld.for_process() is PandaWorld.for_process()
