"""Executors for `grasp_handle` and `pull`, labelled by the automatic teacher.

Each run rebuilds the world, executes the action in PyBullet and returns an `Episode`: the
experience in the core's JSONL format (what the learner may see: the *estimated* context, the
parameters, the teacher's label) plus diagnostics that stay on the simulation side.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from execplain.sim.gripper import ORIENTATIONS, SIM_HZ, Gripper
from execplain.sim.perception import grasp_point_estimate
from execplain.sim.render import snapshot as save_snapshot
from execplain.sim.scenes import HandleScene, PullScene, build_handle_scene, build_pull_scene
from execplain.sim.teacher import Teacher
from execplain.sim.world import process_client, reset_world

__all__ = [
    "Episode",
    "GraspSettings",
    "PullSettings",
    "PULL_SPEED",
    "execute_grasp",
    "execute_pull",
    "object_name",
]

PULL_SPEED = 0.10  # m/s: 0.15 m (d_tau) takes 1.5 s (t_tau), paper eq. (10)


@dataclass(frozen=True)
class Episode:
    """One executed action: the experience record and simulation-side diagnostics."""

    experience: dict[str, Any]
    diagnostics: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return bool(self.experience["success"])

    @property
    def severity(self) -> str:
        return str(self.experience["severity"])


@dataclass(frozen=True)
class GraspSettings:
    """Motion of the grasp: approach from `pre_grasp` m in front, close, pull back."""

    pre_grasp: float = 0.15
    approach_speed: float = 0.20
    slow_distance: float = 0.04
    slow_speed: float = 0.05
    dwell_s: float = 0.15
    open_half_gap: float = 0.052
    grip_force: float = 40.0
    close_s: float = 0.30
    pull_distance: float = 0.08
    pull_speed: float = 0.20
    max_force: float = 60.0
    stiffness: float = 800.0  # N/m: pressing 2.5 cm past a contact reaches the severe threshold


@dataclass(frozen=True)
class PullSettings:
    """Motion of the pull: top grasp at the detected centre, pull at PULL_SPEED, release."""

    approach_height: float = 0.12
    approach_speed: float = 0.30
    open_half_gap: float = 0.055
    grip_force: float = 15.0
    grasp_height: float = 0.015  # above the cup's centre: keeps the palm clear of the rim
    close_s: float = 0.25
    release_s: float = 0.20
    lift: float = 0.10
    settle_s: float = 0.50
    max_force: float = 80.0


def object_name(scene: HandleScene | PullScene) -> str:
    if isinstance(scene, PullScene):
        return scene.object
    return scene.kind


def _experience(action: str, obj: str, context: dict[str, Any], parameters: dict[str, float], label: Any, seed: int) -> dict[str, Any]:
    return {
        "action": action,
        "object": obj,
        "context": context,
        "parameters": {k: round(float(v), 6) for k, v in parameters.items()},
        "success": bool(label.success),
        "severity": label.severity,
        "source": "sim",
        "seed": int(seed),
    }


def execute_grasp(
    scene: HandleScene,
    context: dict[str, Any],
    parameters: dict[str, float],
    seed: int = 0,
    client: int | None = None,
    settings: GraspSettings = GraspSettings(),
    teacher: Teacher = Teacher(),
    snapshot_path: str | Path | None = None,
) -> Episode:
    """Grasp the handle at the estimated box centre + (dx, dy, dz), close, pull back.

    Success: the drawer/door moves with the gripper. Severe: the gripper pushed against the
    furniture (handle or front) with more than `teacher.severe_force_n` during the approach.
    """
    import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

    started = time.process_time()
    client = process_client() if client is None else client
    reset_world(client, gravity=False)  # the arm compensates gravity; the furniture needs none
    built = build_handle_scene(scene, client)
    lo, hi = np.asarray(context["handle_min"]), np.asarray(context["handle_max"])
    target = (lo + hi) / 2 + np.array([parameters["dx"], parameters["dy"], parameters["dz"]])
    orientation = ORIENTATIONS["vertical_bar" if scene.vertical else "horizontal_bar"]
    grip = Gripper.spawn(
        client,
        target - np.array([settings.pre_grasp, 0.0, 0.0]),
        orientation,
        settings.open_half_gap,
        settings.max_force,
        stiffness=settings.stiffness,
    )
    peak_force = [0.0]  # the largest total contact force seen, and the furniture links touched
    peak_links: set[int] = set()

    def monitor() -> None:
        total = 0.0
        for c in p.getContactPoints(grip.body, built.furniture, physicsClientId=client):
            total += c[9]
            peak_links.add(int(c[4]))
        peak_force[0] = max(peak_force[0], total)

    # fast to the last few cm, then slowly, as a careful arm would: an impact at full speed
    # would read as a severe hit whatever the final pose
    steps = grip.move_to(target - np.array([settings.slow_distance, 0.0, 0.0]), settings.approach_speed, hook=monitor)
    steps += grip.move_to(target, settings.slow_speed, hook=monitor)
    dwell = int(settings.dwell_s * SIM_HZ)
    grip.hold(dwell, hook=monitor)
    steps += dwell
    handle_before = np.asarray(p.getLinkState(built.furniture, built.handle_link, physicsClientId=client)[0])
    travel = 0.0
    if peak_force[0] <= teacher.severe_force_n:
        grip.set_fingers(0.0, settings.grip_force)
        close = int(settings.close_s * SIM_HZ)
        grip.hold(close)
        steps += close
        steps += grip.move_to(target - np.array([settings.pull_distance, 0.0, 0.0]), settings.pull_speed, settle_steps=int(0.1 * SIM_HZ))
        handle_after = np.asarray(p.getLinkState(built.furniture, built.handle_link, physicsClientId=client)[0])
        travel = float(handle_before[0] - handle_after[0])
    label = teacher.label_grasp(peak_force[0], travel, settings.pull_distance)
    if snapshot_path is not None:
        cx, cy, cz = map(float, scene.handle_center)
        save_snapshot(client, snapshot_path, (cx, cy, cz))
    diagnostics = {
        "reason": label.reason,
        "max_contact_force": round(peak_force[0], 3),
        "contact_links": sorted(peak_links),
        "handle_travel": round(travel, 5),
        "gripper_target": [round(float(v), 5) for v in target],
        "gripper_final": [round(float(v), 5) for v in grip.actual_position()],
        "true_handle_center": list(scene.handle_center),
        "true_offset": [round(float(v), 5) for v in target - np.asarray(scene.handle_center)],
        "steps": steps,
        "cpu_s": round(time.process_time() - started, 4),
    }
    exp = _experience("grasp_handle", object_name(scene), context, parameters, label, seed)
    return Episode(exp, diagnostics)


def execute_pull(
    scene: PullScene,
    context: dict[str, Any],
    parameters: dict[str, float],
    seed: int = 0,
    client: int | None = None,
    settings: PullSettings = PullSettings(),
    teacher: Teacher = Teacher(),
    snapshot_path: str | Path | None = None,
) -> Episode:
    """Grasp the cup at its detected centre, pull it towards the robot for `duration` s at
    PULL_SPEED, release and retract.

    Success: the cup rests inside the goal region. Severe: the cup left the table.
    """
    import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

    started = time.process_time()
    client = process_client() if client is None else client
    reset_world(client)
    built = build_pull_scene(scene, client)
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 7]))
    gx, gy, gz = grasp_point_estimate(scene, rng)
    target = np.array([gx, gy, gz + settings.grasp_height])
    grip = Gripper.spawn(
        client,
        target + np.array([0.0, 0.0, settings.approach_height]),
        ORIENTATIONS["top_down"],
        settings.open_half_gap,
        settings.max_force,
    )
    duration = max(0.0, float(parameters["duration"]))
    steps = grip.move_to(target, settings.approach_speed)
    grip.set_fingers(0.0, settings.grip_force)
    close = int(settings.close_s * SIM_HZ)
    grip.hold(close)
    grip.lock_fingers(force=60.0)
    steps += close
    if duration > 0:
        end = target - np.array([PULL_SPEED * duration, 0.0, 0.0])
        steps += grip.move_to(end, PULL_SPEED)
    grip.set_fingers(settings.open_half_gap, settings.grip_force)
    release = int(settings.release_s * SIM_HZ)
    grip.hold(release)
    steps += release
    steps += grip.move_to(grip.position + np.array([0.0, 0.0, settings.lift]), settings.approach_speed)
    settle = int(settings.settle_s * SIM_HZ)
    grip.hold(settle)
    steps += settle
    fx, fy, fz = (float(v) for v in p.getBasePositionAndOrientation(built.cup, physicsClientId=client)[0])
    final = (fx, fy, fz)
    label = teacher.label_pull(final, scene.goal_xy, scene.goal_half_size, scene.edge_x, scene.object_position[2])
    if snapshot_path is not None:
        save_snapshot(client, snapshot_path, (scene.edge_x + 0.15, scene.goal_xy[1], scene.table_top))
    diagnostics = {
        "reason": label.reason,
        "object_initial": [round(v, 5) for v in scene.object_position],
        "object_final": [round(v, 5) for v in final],
        "goal": [round(v, 5) for v in scene.goal_position],
        "optimal_duration": round(scene.distance / PULL_SPEED, 4),
        "grasp_point": [round(v, 5) for v in (gx, gy, gz)],
        "steps": steps,
        "cpu_s": round(time.process_time() - started, 4),
    }
    exp = _experience("pull", object_name(scene), context, {"duration": duration}, label, seed)
    return Episode(exp, diagnostics)
