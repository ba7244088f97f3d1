"""Physics-level behaviour of the executors and the automatic teacher."""

from __future__ import annotations

import pytest

from execplain.sim.executors import PULL_SPEED, execute_grasp, execute_pull
from execplain.sim.perception import estimate_pull
from execplain.sim.scenes import PullScene

from .cases import handle_case, offset_parameters

KINDS = ("drawer_handle", "fridge_handle")


def along(kind: str, d: float) -> tuple[float, float, float]:
    return (0.0, d, 0.0) if kind == "drawer_handle" else (0.0, 0.0, d)


def across(kind: str, d: float) -> tuple[float, float, float]:
    return (0.0, 0.0, d) if kind == "drawer_handle" else (0.0, d, 0.0)


@pytest.mark.parametrize("kind", KINDS)
def test_centred_grasp_in_front_of_the_handle_opens_it(kind: str, client: int) -> None:
    scene, ctx = handle_case(kind)
    ep = execute_grasp(scene, ctx, offset_parameters(scene, ctx, (0.0, 0.0, 0.0)), client=client)
    assert ep.success and ep.severity == "none"
    assert ep.diagnostics["handle_travel"] > 0.06  # the handle followed most of the 8 cm pull


@pytest.mark.parametrize("kind", KINDS)
def test_grasp_20cm_along_the_handle_misses(kind: str, client: int) -> None:
    scene, ctx = handle_case(kind)
    ep = execute_grasp(scene, ctx, offset_parameters(scene, ctx, along(kind, 0.20)), client=client)
    assert not ep.success and ep.severity == "failure"
    assert abs(ep.diagnostics["handle_travel"]) < 0.01


@pytest.mark.parametrize("kind", KINDS)
def test_driving_10cm_past_the_handle_front_is_severe(kind: str, client: int) -> None:
    scene, ctx = handle_case(kind)
    ep = execute_grasp(scene, ctx, offset_parameters(scene, ctx, (0.10, 0.0, 0.0)), client=client)
    assert ep.severity == "severe" and not ep.success
    assert ep.diagnostics["max_contact_force"] > 25.0


@pytest.mark.parametrize("kind", KINDS)
def test_grasp_too_far_across_the_bar_fails(kind: str, client: int) -> None:
    scene, ctx = handle_case(kind)
    ep = execute_grasp(scene, ctx, offset_parameters(scene, ctx, across(kind, 0.10)), client=client)
    assert not ep.success


@pytest.mark.parametrize("kind", KINDS)
def test_the_estimate_is_biased_in_depth_so_success_lies_in_front(kind: str, client: int) -> None:
    scene, ctx = handle_case(kind)
    params = offset_parameters(scene, ctx, (0.0, 0.0, 0.0))
    assert params["dx"] < -0.10  # paper: successful x offsets > 10 cm from the estimate
    assert execute_grasp(scene, ctx, params, client=client).success


def _pull_scene(distance: float) -> PullScene:
    return PullScene(edge_x=0.45, table_top=0.72, goal_xy=(0.52, 0.03), distance=distance)


@pytest.mark.parametrize("distance", [0.0, 0.10, 0.28])
def test_pull_for_the_optimal_duration_lands_in_the_goal(distance: float, client: int) -> None:
    scene = _pull_scene(distance)
    ep = execute_pull(scene, estimate_pull(scene), {"duration": distance / PULL_SPEED}, seed=1, client=client)
    assert ep.success and ep.severity == "none", ep.diagnostics["reason"]


def test_too_short_a_pull_stops_short_of_the_goal(client: int) -> None:
    scene = _pull_scene(0.28)
    ep = execute_pull(scene, estimate_pull(scene), {"duration": 1.0}, seed=1, client=client)
    assert ep.severity == "failure"
    assert ep.diagnostics["object_final"][0] > scene.goal_xy[0] + scene.goal_half_size


def test_a_very_long_pull_drops_the_object_off_the_edge(client: int) -> None:
    scene = _pull_scene(0.10)
    ep = execute_pull(scene, estimate_pull(scene), {"duration": 4.0}, seed=1, client=client)
    assert ep.severity == "severe" and not ep.success
    assert ep.diagnostics["object_final"][2] < scene.table_top


def _strip(ep):  # type: ignore[no-untyped-def]
    diag = {k: v for k, v in ep.diagnostics.items() if k != "cpu_s"}
    return ep.experience, diag


@pytest.mark.parametrize("kind", KINDS)
def test_same_seed_same_grasp_outcome(kind: str, client: int) -> None:
    scene, ctx = handle_case(kind, seed=11)
    params = offset_parameters(scene, ctx, (0.01, 0.05, 0.0))
    a = execute_grasp(scene, ctx, params, seed=5, client=client)
    b = execute_grasp(scene, ctx, params, seed=5, client=client)
    assert _strip(a) == _strip(b)


def test_same_seed_same_pull_outcome(client: int) -> None:
    scene = _pull_scene(0.2)
    a = execute_pull(scene, estimate_pull(scene), {"duration": 2.2}, seed=9, client=client)
    b = execute_pull(scene, estimate_pull(scene), {"duration": 2.2}, seed=9, client=client)
    assert _strip(a) == _strip(b)
