"""Grasp-and-open and pulling with the Panda, labelled by the automatic teacher.

An episode plans first: the whole Cartesian path (approach, grasp, pull along the drawer's axis or
the door's arc, or the object's pull line) goes through IK waypoint by waypoint; a path with a
waypoint the arm cannot reach (IK residual, joint limits) is not executed and is a failure with its
own reason. Otherwise the joint motors track it. The teacher judges as in the floating world
(handle travel; the object resting in its goal region) and adds the robot's own severe failures:
any robot link pressing on the furniture or the table above the force threshold.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation

from execplain.sim.executors import PULL_SPEED, Episode, object_name
from execplain.sim.executors import _experience as floating_experience
from execplain.sim.gripper import DT, SIM_HZ
from execplain.sim.panda.arm import (
    FINGER_JOINTS,
    FINGER_PAD_DEPTH,
    HAND_ABOVE_GRASP,
    HAND_HALF_THICKNESS,
    HAND_ORIENTATIONS,
    HOME,
    MAX_HALF_GAP,
    JointPath,
)
from execplain.sim.panda.compliance import Compliance, compliant_pull
from execplain.sim.panda.perception import ObservedScene
from execplain.sim.panda.world import PandaWorld, handle_axis_from_scene
from execplain.sim.render import snapshot as save_snapshot
from execplain.sim.scenes import BuiltPullScene, HandleScene, PullScene
from execplain.sim.teacher import Label, Teacher

__all__ = ["PandaGraspSettings", "PandaPullSettings", "execute_panda", "execute_panda_grasp", "execute_panda_pull", "fits_open_hand"]


@dataclass(frozen=True)
class PandaGraspSettings:
    """Motion of the grasp (m, m/s, s, N): approach from `pre_grasp` in front, close, pull, release."""

    pre_grasp: float = 0.15
    approach_speed: float = 0.20
    slow_distance: float = 0.04
    slow_speed: float = 0.05
    dwell_s: float = 0.15
    grip_force: float = 40.0
    close_s: float = 0.40
    pull_distance: float = 0.08
    pull_speed: float = 0.15
    step_m: float = 0.01  # Cartesian waypoint spacing
    transit_speed_fraction: float = 0.5  # of the joints' speed limits, home to the pre-grasp


@dataclass(frozen=True)
class PandaPullSettings:
    """Motion of the pull: a top grasp at the detected centre (or a hook behind an object wider
    than the open hand), pull at PULL_SPEED for the duration, release, lift."""

    approach_height: float = 0.12
    approach_speed: float = 0.25
    grasp_height: float = 0.015  # grasp frame above the detected centre, unless the palm would then touch the top
    palm_clearance: float = 0.01  # the hand's underside this far above the detected top
    grip_force: float = 20.0
    close_s: float = 0.40
    release_s: float = 0.20
    lift: float = 0.10
    settle_s: float = 0.50
    top_grasp_clearance: float = 0.01  # m a side between the open pads and the object: the detection's error
    back_off: float = 0.02  # m away from the object before a hook lifts
    back_off_speed: float = 0.05
    hook_clearance: float = HAND_HALF_THICKNESS + 0.01  # fingers behind the far side: the hand's body clears the rim
    hook_height: float = 0.035  # above the table top
    step_m: float = 0.01
    transit_speed_fraction: float = 0.5
    compliance: Compliance = Compliance()  # the hand's spring while a hook pulls


class _Contacts:
    """Peak contact force (N) per robot link against the given bodies, step by step, and the
    arm's reflex: the first step whose external force on the arm passes `reflex_force_n` stops it
    (as a Franka's collision behaviour does); the step returns True from then on."""

    def __init__(self, client: int, robot: int, others: list[int], names: dict[int, str], reflex_force_n: float) -> None:
        self.client, self.robot, self.others, self.names = client, robot, others, names
        self.reflex_force_n = reflex_force_n
        self.peak: dict[int, float] = {}
        self.peak_total = 0.0
        self.last_total = 0.0
        self.ignore: set[tuple[int, int, int]] = set()  # (robot link, body, body link): the grasp itself
        self.reflex: dict[str, Any] | None = None
        self.step = 0

    def __call__(self) -> bool:
        self.step += 1
        per_link: dict[int, float] = {}
        for body in self.others:
            for c in p.getContactPoints(self.robot, body, physicsClientId=self.client):
                if (c[3], body, c[4]) in self.ignore:
                    continue
                per_link[c[3]] = per_link.get(c[3], 0.0) + c[9]
        for link, force in per_link.items():
            self.peak[link] = max(self.peak.get(link, 0.0), force)
        total = sum(per_link.values())
        self.peak_total = max(self.peak_total, total)
        if self.reflex is None and total > self.reflex_force_n:
            link = max(per_link, key=per_link.__getitem__)
            self.reflex = {
                "link": self.names.get(link, str(link)),
                "force_n": round(total, 3),
                "force_before_n": round(self.last_total, 3),
                "threshold_n": self.reflex_force_n,
                "step": self.step,
            }
        self.last_total = total
        return self.reflex is not None

    @property
    def tripped(self) -> bool:
        return self.reflex is not None

    def report(self) -> list[dict[str, Any]]:
        return [{"link": self.names.get(k, str(k)), "peak_force_n": round(v, 3)} for k, v in sorted(self.peak.items()) if v > 0]


def _link_names(client: int, body: int) -> dict[int, str]:
    names = {-1: "panda_link0"}
    for j in range(p.getNumJoints(body, physicsClientId=client)):
        names[j] = p.getJointInfo(body, j, physicsClientId=client)[12].decode()
    return names


def _line(start: np.ndarray, end: np.ndarray, step: float) -> list[np.ndarray]:
    n = max(1, int(np.ceil(np.linalg.norm(end - start) / step)))
    return [start + (end - start) * (i / n) for i in range(1, n + 1)]


def _steps(distance: float, speed: float) -> int:
    return max(1, round(distance / (speed * DT)))


def _experience(action: str, obj: str, context: dict[str, Any], parameters: dict[str, float], label: Label, seed: int) -> dict[str, Any]:
    return floating_experience(action, obj, context, parameters, label, seed)


def _unreachable(plan: JointPath) -> Label:
    f = plan.failure
    assert f is not None
    what = "IK residual" if f.reason == "ik_residual" else "joint limits"
    return Label(False, "failure", f"unreachable ({what}): {f.detail}")


def _hold(arm: Any, seconds: float, contacts: _Contacts) -> int:
    """Hold the arm where it is for ``seconds`` (whole physics steps), recording contacts; the steps
    taken (none once the reflex has stopped the arm)."""
    return 0 if contacts.tripped else int(arm.hold(int(seconds * SIM_HZ), contacts))


def _follow(arm: Any, configurations: Any, steps_per_waypoint: list[int], contacts: _Contacts) -> int:
    """Track a joint path recording contacts; nothing once the reflex has stopped the arm."""
    return 0 if contacts.tripped else int(arm.follow(configurations, steps_per_waypoint, contacts))


def _reflex_label(contacts: _Contacts, what: str) -> Label:
    r = contacts.reflex
    assert r is not None
    return Label(
        False, "severe", f"reflex stop: the arm pressed {what} with {r['force_n']:.1f} N ({r['link']}; threshold {r['threshold_n']:.0f} N)"
    )


def _diagnostics(
    label: Label, plan: Any, observed: ObservedScene, contacts: _Contacts, action: dict[str, Any], steps: int, started: float
) -> dict[str, Any]:
    """An episode's diagnostics: what both actions report, with the action's own entries in between."""
    return {
        "world": "panda",
        "reason": label.reason,
        "ik_error_m": plan.ik_error_m,
        "estimate_error_m": list(observed.observation.estimate_error_m),
        "estimate_points": observed.observation.points,
        "contacts": contacts.report(),
        "max_contact_force": round(contacts.peak_total, 3),
        "reflex": contacts.reflex,
        **action,
        "base": [*observed.scene.base.position, observed.scene.base.yaw],
        "steps": steps,
        "cpu_s": round(time.process_time() - started, 4),
    }


def _transit_steps(world: PandaWorld, q_from: np.ndarray, q_to: tuple[float, ...], fraction: float) -> int:
    return int(np.ceil(float(np.max(np.abs(np.asarray(q_to) - q_from) / (world.arm.max_speed * fraction * DT)))))


def execute_panda_grasp(
    observed: ObservedScene,
    parameters: dict[str, float],
    seed: int = 0,
    settings: PandaGraspSettings = PandaGraspSettings(),
    teacher: Teacher = Teacher(),
    snapshot_path: str | Path | None = None,
    world: PandaWorld | None = None,
) -> Episode:
    """Grasp the handle at the estimated box centre + (dx, dy, dz), close, open the drawer or door.

    Success: the handle travels with the hand. Severe: a robot link pressed on the furniture with
    more than `teacher.severe_force_n`. Unreachable: the path failed IK (not executed)."""

    started = time.process_time()
    world = PandaWorld.for_process() if world is None else world
    scene = observed.scene.scene
    assert isinstance(scene, HandleScene)
    context = observed.observation.context
    built = world.stage(observed.scene)
    arm, client = world.arm, world.client
    lo, hi = np.asarray(context["handle_min"]), np.asarray(context["handle_max"])
    target = (lo + hi) / 2 + np.array([parameters["dx"], parameters["dy"], parameters["dz"]])
    orn = HAND_ORIENTATIONS["vertical_bar" if scene.vertical else "horizontal_bar"]
    pre = target - np.array([settings.pre_grasp, 0.0, 0.0])
    slow_from = target - np.array([settings.slow_distance, 0.0, 0.0])
    fast = _line(pre, slow_from, settings.step_m)
    slow = _line(slow_from, target, settings.step_m)
    kind, axis, origin = handle_axis_from_scene(scene)
    pulled: list[tuple[np.ndarray, tuple[float, ...]]] = []
    n_pull = max(1, int(np.ceil(settings.pull_distance / settings.step_m)))
    if kind == "prismatic":
        pulled = [(target + axis * settings.pull_distance * (i / n_pull), orn) for i in range(1, n_pull + 1)]
    else:  # along the door's arc about its hinge, the hand turning with the door
        arm_r = target - origin
        radius = float(np.linalg.norm(arm_r - axis * (arm_r @ axis)))
        angle = settings.pull_distance / max(radius, 1e-3)
        for i in range(1, n_pull + 1):
            R = Rotation.from_rotvec(axis * angle * (i / n_pull))
            pulled.append((origin + R.apply(arm_r), tuple((R * Rotation.from_quat(orn)).as_quat())))
    waypoints = [pre, *fast, *slow, *[w for w, _ in pulled]]
    orientations = [orn] * (1 + len(fast) + len(slow)) + [o for _, o in pulled]
    plan = arm.plan(waypoints, orientations, np.asarray(HOME))
    names = _link_names(client, arm.body)
    contacts = _Contacts(client, arm.body, [built.furniture], names, teacher.severe_force_n)  # type: ignore[union-attr]
    travel, steps = 0.0, 0
    if plan.failure is not None:
        label = _unreachable(plan)
    else:
        q = plan.configurations
        n_fast, n_slow = len(fast), len(slow)
        steps += _follow(arm, [q[0]], [_transit_steps(world, np.asarray(HOME), q[0], settings.transit_speed_fraction)], contacts)
        steps += _follow(arm, q[1 : 1 + n_fast], [_steps(settings.step_m, settings.approach_speed)] * n_fast, contacts)
        steps += _follow(arm, q[1 + n_fast : 1 + n_fast + n_slow], [_steps(settings.step_m, settings.slow_speed)] * n_slow, contacts)
        steps += _hold(arm, settings.dwell_s, contacts)
        if not contacts.tripped:
            handle_before = np.asarray(p.getLinkState(built.furniture, built.handle_link, physicsClientId=client)[0])  # type: ignore[union-attr]
            # the fingers closing on the handle are the grasp, not a collision
            contacts.ignore = {(f, built.furniture, built.handle_link) for f in FINGER_JOINTS}  # type: ignore[union-attr]
            arm.set_fingers(0.0, settings.grip_force)
            steps += _hold(arm, settings.close_s, contacts)
            steps += _follow(arm, q[1 + n_fast + n_slow :], [_steps(settings.step_m, settings.pull_speed)] * len(pulled), contacts)
            steps += _hold(arm, 0.1, contacts)
            handle_after = np.asarray(p.getLinkState(built.furniture, built.handle_link, physicsClientId=client)[0])  # type: ignore[union-attr]
            travel = float(handle_before[0] - handle_after[0])
            arm.set_fingers(MAX_HALF_GAP, settings.grip_force)
        label = (
            _reflex_label(contacts, "the furniture")
            if contacts.tripped
            else teacher.label_grasp(contacts.peak_total, travel, settings.pull_distance)
        )
    if snapshot_path is not None:
        save_snapshot(client, snapshot_path, tuple(float(v) for v in (np.asarray(scene.handle_center) - np.array([0.25, 0.0, 0.0]))))  # type: ignore[arg-type]
    hand = arm.grasp_pose()[0]
    action = {
        "handle_travel": round(travel, 5),
        "gripper_target": [round(float(v), 5) for v in target],
        "gripper_final": [round(float(v), 5) for v in hand],
        "true_handle_center": list(scene.handle_center),
        "true_offset": [round(float(v), 5) for v in target - np.asarray(scene.handle_center)],
    }
    diagnostics = _diagnostics(label, plan, observed, contacts, action, steps, started)
    return Episode(_experience("grasp_handle", object_name(scene), context, parameters, label, seed), diagnostics)


def fits_open_hand(radius: float, clearance: float) -> bool:
    """Whether an object of `radius` (m) fits between the open fingers' pads with `clearance` (m)
    to spare on each side: the detected centre's error must not put a finger on the rim."""
    return 2 * radius <= 2 * (MAX_HALF_GAP - FINGER_PAD_DEPTH - clearance)


def _object_position(client: int, body: int) -> np.ndarray:
    return np.asarray(p.getBasePositionAndOrientation(body, physicsClientId=client)[0], dtype=float)


def execute_panda_pull(
    observed: ObservedScene,
    parameters: dict[str, float],
    seed: int = 0,
    settings: PandaPullSettings = PandaPullSettings(),
    teacher: Teacher = Teacher(),
    snapshot_path: str | Path | None = None,
    world: PandaWorld | None = None,
) -> Episode:
    """Grasp the object from above at its detected centre when it fits the open hand with room for
    the detection's error (otherwise hook it from behind with the closed fingers), pull towards the
    robot for `duration` s at PULL_SPEED, let go (open the fingers; a hook first backs off the
    object), lift.

    Success: the object rests in the goal region. Severe: it left the table, or a robot link
    pressed on the table with more than `teacher.severe_force_n` (the reflex stops the arm there)."""

    started = time.process_time()
    world = PandaWorld.for_process() if world is None else world
    scene = observed.scene.scene
    assert isinstance(scene, PullScene)
    context = observed.observation.context
    built = world.stage(observed.scene)
    assert isinstance(built, BuiltPullScene)
    arm, client = world.arm, world.client
    assert observed.observation.grasp_point is not None
    gx, gy, gz = observed.observation.grasp_point
    duration = max(0.0, float(parameters["duration"]))
    hook = not fits_open_hand(scene.cup_radius, settings.top_grasp_clearance)
    orn = HAND_ORIENTATIONS["top_down_across" if hook else "top_down"]
    if hook:  # closed fingers down behind the object's far side, the hand's thin side towards it
        target = np.array([gx + scene.cup_radius + settings.hook_clearance, gy, scene.table_top + settings.hook_height])
    else:
        # the palm pressing on the rim would tilt the object and wedge it between palm and fingers
        top = observed.observation.object_top
        gz_top = np.inf if top is None else top - HAND_ABOVE_GRASP - settings.palm_clearance
        target = np.array([gx, gy, min(gz + settings.grasp_height, gz_top)])
    above = target + np.array([0.0, 0.0, settings.approach_height])
    down = _line(above, target, settings.step_m)
    end = target - np.array([PULL_SPEED * duration, 0.0, 0.0])
    pull = _line(target, end, settings.step_m) if duration > 0 else []
    # a hook backs off the object before it lifts: lifting while it presses on the rim would drag the object up
    away = end + np.array([settings.back_off if hook else 0.0, 0.0, 0.0])
    back = _line(end, away, settings.step_m) if hook else []
    lift = _line(away, away + np.array([0.0, 0.0, settings.lift]), settings.step_m)
    waypoints = [above, *down, *pull, *back, *lift]
    plan = arm.plan(waypoints, [orn] * len(waypoints), np.asarray(HOME))
    contacts = _Contacts(client, arm.body, [built.table], _link_names(client, arm.body), teacher.severe_force_n)
    steps = 0
    initial = np.asarray(scene.object_position, dtype=float)
    after_pull = initial
    if plan.failure is not None:
        label = _unreachable(plan)
        final = initial
    else:
        q = plan.configurations
        i_pull, i_back = 1 + len(down), 1 + len(down) + len(pull)
        i_lift = i_back + len(back)
        if hook:
            arm.set_fingers(0.0, settings.grip_force)
        steps += _follow(arm, [q[0]], [_transit_steps(world, np.asarray(HOME), q[0], settings.transit_speed_fraction)], contacts)
        steps += _follow(arm, q[1:i_pull], [_steps(settings.step_m, settings.approach_speed)] * len(down), contacts)
        if not hook and not contacts.tripped:
            arm.set_fingers(0.0, settings.grip_force)
            steps += _hold(arm, settings.close_s, contacts)
        release = int(settings.release_s * SIM_HZ)
        if hook and pull and not contacts.tripped:
            # the hook pulls through the hand's spring, which holds on through the release's wait
            path = [q[i_pull - 1], *q[i_pull:i_back]]
            steps += compliant_pull(arm, path, PULL_SPEED * duration, PULL_SPEED, release, built.cup, settings.compliance, contacts)
            after_pull = _object_position(client, built.cup)
        else:
            if pull:  # _line's segments are equal: PULL_SPEED exact
                lengths = [float(np.linalg.norm(b - a)) for a, b in zip([target, *pull[:-1]], pull)]
                steps += _follow(arm, q[i_pull:i_back], [_steps(d, PULL_SPEED) for d in lengths], contacts)
            after_pull = _object_position(client, built.cup)
            if not contacts.tripped:
                arm.set_fingers(MAX_HALF_GAP, settings.grip_force)
            steps += _hold(arm, settings.release_s, contacts)
        steps += _follow(arm, q[i_back:i_lift], [_steps(settings.step_m, settings.back_off_speed)] * len(back), contacts)
        steps += _follow(arm, q[i_lift:], [_steps(settings.step_m, settings.approach_speed)] * len(lift), contacts)
        # the object settles whether or not the reflex stopped the arm; contacts after a stop are not the controller's
        steps += arm.hold(int(settings.settle_s * SIM_HZ)) if contacts.tripped else _hold(arm, settings.settle_s, contacts)
        final = _object_position(client, built.cup)
        label = teacher.label_pull(tuple(final), scene.goal_xy, scene.goal_half_size, scene.edge_x, scene.object_position[2])
        if label.severity != "severe" and contacts.tripped:
            label = _reflex_label(contacts, "the table")
    if snapshot_path is not None:
        save_snapshot(client, snapshot_path, (scene.edge_x, scene.goal_xy[1], scene.table_top))
    action = {
        "grasp": "hook" if hook else "top",
        "object_initial": [round(float(v), 5) for v in initial],
        "object_after_pull": [round(float(v), 5) for v in after_pull],
        "object_final": [round(float(v), 5) for v in final],
        "pull_displacement_m": [round(float(v), 5) for v in after_pull - initial],
        "release_displacement_m": [round(float(v), 5) for v in final - after_pull],
        "goal": [round(v, 5) for v in scene.goal_position],
        "optimal_duration": round(scene.distance / PULL_SPEED, 4),
        "grasp_point": [round(v, 5) for v in (gx, gy, gz)],
    }
    diagnostics = _diagnostics(label, plan, observed, contacts, action, steps, started)
    return Episode(_experience("pull", object_name(scene), context, {"duration": duration}, label, seed), diagnostics)


def execute_panda(observed: ObservedScene, parameters: dict[str, float], seed: int = 0, snapshot_path: str | Path | None = None) -> Episode:
    """Run the scene's action in this process's panda world."""
    if isinstance(observed.scene.scene, HandleScene):
        return execute_panda_grasp(observed, parameters, seed, snapshot_path=snapshot_path)
    return execute_panda_pull(observed, parameters, seed, snapshot_path=snapshot_path)
