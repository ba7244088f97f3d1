"""The Panda's IK: reachable targets are reached within tolerance, unreachable ones reported."""

from __future__ import annotations

import numpy as np
import pytest

from execplain.sim.panda.arm import HAND_ORIENTATIONS, HOME, PandaArm
from execplain.sim.world import connect


@pytest.fixture(scope="module")
def arm() -> PandaArm:
    return PandaArm.load(connect(), (0.0, 0.0, 0.3), (0.0, 0.0, 0.0, 1.0))


@pytest.mark.parametrize(
    ("orientation", "target"),
    [
        ("horizontal_bar", (0.70, 0.0, 0.80)),
        ("horizontal_bar", (0.55, 0.10, 0.80)),
        ("vertical_bar", (0.60, -0.05, 0.90)),
        ("top_down", (0.50, 0.05, 0.60)),
    ],
)
def test_a_reachable_target_is_reached_within_tolerance(arm: PandaArm, orientation: str, target: tuple[float, ...]) -> None:
    plan = arm.plan([np.asarray(target)], [HAND_ORIENTATIONS[orientation]], np.asarray(HOME))
    assert plan.failure is None
    assert plan.ik_error_m <= arm.tolerance_m
    arm.reset((0.0, 0.0, 0.3), (0.0, 0.0, 0.0, 1.0), q=plan.configurations[0])
    position, orn = arm.grasp_pose()
    assert np.linalg.norm(position - np.asarray(target)) <= arm.tolerance_m
    assert abs(abs(float(np.dot(orn, HAND_ORIENTATIONS[orientation]))) - 1.0) < 1e-3  # same rotation
    q = np.asarray(plan.configurations[0])
    assert np.all(q >= arm.lower - arm.limit_margin) and np.all(q <= arm.upper + arm.limit_margin)


def test_a_target_beyond_the_reach_is_reported_with_its_residual(arm: PandaArm) -> None:
    plan = arm.plan([np.array([1.6, 0.0, 0.5])], [HAND_ORIENTATIONS["horizontal_bar"]], np.asarray(HOME))
    assert plan.failure is not None and plan.failure.reason == "ik_residual"
    assert plan.failure.ik_error_m > 0.5  # about 1.6 m - the Panda's ~0.9 m reach


def test_a_path_fails_at_its_first_unreachable_waypoint(arm: PandaArm) -> None:
    points = [np.array([x, 0.0, 0.80]) for x in (*np.arange(0.60, 0.705, 0.01), 1.5)]  # 1 cm steps, then a jump
    plan = arm.plan(points, [HAND_ORIENTATIONS["horizontal_bar"]] * len(points), np.asarray(HOME))
    assert plan.failure is not None and plan.failure.waypoint == len(points) - 1
    assert len(plan.configurations) == len(points) - 1


def test_planning_leaves_the_joints_where_they_were(arm: PandaArm) -> None:
    arm.reset((0.0, 0.0, 0.3), (0.0, 0.0, 0.0, 1.0))
    arm.plan([np.array([0.7, 0.0, 0.7])], [HAND_ORIENTATIONS["horizontal_bar"]], np.asarray(HOME))
    assert np.allclose(arm.joint_positions(), HOME)


def test_joint_limits_are_refused_not_clipped_silently(arm: PandaArm) -> None:
    # joint 4 of the Panda never straightens (upper limit 0 rad): a solution asking for it is refused
    q = np.asarray(HOME, dtype=float).copy()
    q[3] = 0.3
    assert arm._outside(q)
    assert not arm._outside(np.asarray(HOME))
