"""A Franka Panda from pybullet_data on a mobile base: loading, IK through joint limits, motion.

One arm is loaded per physics client and kept between episodes (loading costs ~200 ms cold,
~50 ms warm); `PandaArm.reset` puts it back in its home configuration. Motion is planned first
(IK along a Cartesian path, every waypoint checked for its residual and the joint limits) and then
executed by the joint motors under position control with the URDF's torque and speed limits.
Poses are (point, quaternion xyzw) pairs in the world frame; `X_from_Y` names a transform.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p
import pybullet_data
from scipy.spatial.transform import Rotation

__all__ = [
    "ARM_CONTACT_DAMPING",
    "ARM_CONTACT_STIFFNESS",
    "ARM_JOINTS",
    "FINGER_JOINTS",
    "FINGER_PAD_DEPTH",
    "GRASP_LINK",
    "HAND_ORIENTATIONS",
    "HOME",
    "MAX_HALF_GAP",
    "HAND_HALF_THICKNESS",
    "HAND_ABOVE_GRASP",
    "PARK",
    "PandaArm",
    "Plan",
    "ReachFailure",
]

ARM_JOINTS = (0, 1, 2, 3, 4, 5, 6)
FINGER_JOINTS = (9, 10)
GRASP_LINK = 11  # panda_grasptarget: between the finger pads, z out of the hand, fingers along y
MAX_HALF_GAP = 0.04  # m, each finger (the Panda hand opens 8 cm)
FINGER_PAD_DEPTH = 0.004  # m: the pads' inner faces stand this far inside each finger joint (open pads 7.2 cm apart)
HAND_HALF_THICKNESS = 0.036  # m: the hand body across its fingers' travel, from the grasp frame
HAND_ABOVE_GRASP = 0.035  # m: the hand body's underside above the grasp frame
# The arm's links (not the fingers, which must hold a bar) meet the world through a compliant
# contact: the Panda's joint-level compliance at the hand, about 10 kN/m, lumped into the contact;
# a perfectly rigid position-controlled arm would report impacts of hundreds of newtons.
ARM_CONTACT_STIFFNESS = 1.0e4  # N/m
ARM_CONTACT_DAMPING = 30.0  # N s/m
# A tucked-in home configuration: elbow up, hand high and back, out of the head camera's view of the work space.
HOME = (0.0, -1.2, 0.0, -2.6, 0.0, 1.6, 0.785)
# A second IK seed for targets low and far in front of the base.
REACH_LOW = (0.0, 0.6, 0.0, -1.4, 0.0, 2.4, 0.785)
# Parked while the head camera looks: turned to face backwards, out of its view.
PARK = (2.9, 1.0, 0.0, -2.5, 0.0, 1.6, 0.785)

# Rotation matrices (columns = hand x, y, z in the world) -> quaternions of the grasp frame.
_R = {
    # approach along +x, fingers closing along z: around a horizontal bar
    "horizontal_bar": np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
    # approach along +x, fingers closing along y: around a vertical bar
    "vertical_bar": np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]),
    # fingers pointing down, closing along x (top grasp; the pull direction)
    "top_down": np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]),
    # fingers pointing down, closing along y: the hand's thin side (not its 21 cm length) faces the pull (a hook)
    "top_down_across": np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]),
}


def _quat_from_matrix(m: np.ndarray) -> tuple[float, float, float, float]:
    q = Rotation.from_matrix(m).as_quat()
    return tuple(float(v) for v in q)  # type: ignore[return-value]


HAND_ORIENTATIONS: dict[str, tuple[float, float, float, float]] = {k: _quat_from_matrix(v) for k, v in _R.items()}

WRIST_TURNS = (0.0, np.pi / 2, -np.pi / 2)

# Called after every physics step; True stops the motion there (the arm's reflex).
StepHook = Callable[[], bool]


@dataclass(frozen=True)
class ReachFailure:
    """Why a planned path cannot be executed: which waypoint, and the numbers behind it."""

    reason: str  # "ik_residual" | "joint_limits"
    waypoint: int
    ik_error_m: float
    detail: str


@dataclass(frozen=True)
class Plan:
    """Joint configurations for a Cartesian path; `failure` is None when every waypoint is reached."""

    configurations: tuple[tuple[float, ...], ...]
    ik_error_m: float  # largest position residual over the waypoints
    failure: ReachFailure | None = None


class PandaArm:
    """The Panda in one physics client; `base_from_world` is where the mobile base stopped."""

    tolerance_m = 0.01  # a waypoint is reached when FK(IK(target)) lies this close to it
    orientation_tolerance_rad = 0.05  # about 3 deg
    limit_margin = 1e-3  # rad: IK solutions outside [lower - margin, upper + margin] are refused

    def __init__(self, client: int, body: int) -> None:
        self.client = client
        self.body = body
        info = [p.getJointInfo(body, j, physicsClientId=client) for j in ARM_JOINTS]
        self.lower = np.array([i[8] for i in info])
        self.upper = np.array([i[9] for i in info])
        self.max_torque = np.array([i[10] for i in info])
        self.max_speed = np.array([i[11] for i in info])

    @classmethod
    def load(cls, client: int, position: Sequence[float], orientation: Sequence[float]) -> PandaArm:
        """Load the Panda (fixed base) at the base pose, with the fingers geared to stay centred."""
        path = f"{pybullet_data.getDataPath()}/franka_panda/panda.urdf"
        flags = p.URDF_ENABLE_CACHED_GRAPHICS_SHAPES | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
        body = p.loadURDF(path, list(position), list(orientation), useFixedBase=True, flags=flags, physicsClientId=client)
        gear = p.createConstraint(
            body, FINGER_JOINTS[0], body, FINGER_JOINTS[1], p.JOINT_GEAR, [1, 0, 0], [0, 0, 0], [0, 0, 0], physicsClientId=client
        )
        p.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=50, physicsClientId=client)
        for j in range(p.getNumJoints(body, physicsClientId=client)):
            p.changeDynamics(body, j, linearDamping=0.0, angularDamping=0.0, physicsClientId=client)
        for j in FINGER_JOINTS:
            p.changeDynamics(body, j, lateralFriction=1.5, physicsClientId=client)
        for j in range(-1, min(FINGER_JOINTS)):
            p.changeDynamics(body, j, contactStiffness=ARM_CONTACT_STIFFNESS, contactDamping=ARM_CONTACT_DAMPING, physicsClientId=client)
        arm = cls(client, body)
        arm.reset(position, orientation)
        return arm

    def reset(
        self, position: Sequence[float], orientation: Sequence[float], half_gap: float = MAX_HALF_GAP, q: Sequence[float] = HOME
    ) -> None:
        """Move the base to its pose and the joints to `q` at rest, motors holding them there."""
        p.resetBasePositionAndOrientation(self.body, list(position), list(orientation), physicsClientId=self.client)
        for j, v in zip(ARM_JOINTS, q):
            p.resetJointState(self.body, j, v, 0.0, physicsClientId=self.client)
        for j in FINGER_JOINTS:
            p.resetJointState(self.body, j, half_gap, 0.0, physicsClientId=self.client)
        self.command(np.asarray(q))
        self.set_fingers(half_gap, force=20.0)

    # -- kinematics ----------------------------------------------------------------------------

    def joint_positions(self) -> np.ndarray:
        return np.array([s[0] for s in p.getJointStates(self.body, ARM_JOINTS, physicsClientId=self.client)])

    def grasp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World pose of the grasp frame (FK of the current joint state)."""
        state = p.getLinkState(self.body, GRASP_LINK, computeForwardKinematics=True, physicsClientId=self.client)
        return np.asarray(state[4]), np.asarray(state[5])

    def _set(self, q: np.ndarray) -> None:
        for j, v in zip(ARM_JOINTS, q):
            p.resetJointState(self.body, j, float(v), 0.0, physicsClientId=self.client)

    def solve(self, target: np.ndarray, orientation: Sequence[float], seed_q: np.ndarray, iterations: int = 40) -> tuple[np.ndarray, float]:
        """IK for the grasp frame from `seed_q`: PyBullet's null-space IK for a first guess, then
        damped least squares on position and orientation with the joints clamped to their limits.
        Returns the configuration and its FK position residual (m); a hand left turned more than
        `orientation_tolerance_rad` from `orientation` counts as not reached. Moves the joints."""

        q = np.asarray(seed_q, dtype=float)
        self._set(q)
        sol = p.calculateInverseKinematics(
            self.body,
            GRASP_LINK,
            target.tolist(),
            list(orientation),
            lowerLimits=self.lower.tolist(),
            upperLimits=self.upper.tolist(),
            jointRanges=(self.upper - self.lower).tolist(),
            restPoses=list(q),
            maxNumIterations=100,
            residualThreshold=1e-5,
            physicsClientId=self.client,
        )
        q = np.clip(np.asarray(sol[: len(ARM_JOINTS)]), self.lower, self.upper)
        goal = Rotation.from_quat(orientation)
        zeros = [0.0] * (len(ARM_JOINTS) + len(FINGER_JOINTS))
        residual, turn = float("inf"), float("inf")
        for _ in range(iterations):
            self._set(q)
            position, orn = self.grasp_pose()
            e_pos = target - position
            e_rot = (goal * Rotation.from_quat(orn).inv()).as_rotvec()
            residual, turn = float(np.linalg.norm(e_pos)), float(np.linalg.norm(e_rot))
            if residual < 2e-4 and turn < 2e-3:
                break
            fingers = [s[0] for s in p.getJointStates(self.body, FINGER_JOINTS, physicsClientId=self.client)]
            lin, ang = p.calculateJacobian(
                self.body, GRASP_LINK, [0.0, 0.0, 0.0], [*map(float, q), *fingers], zeros, zeros, physicsClientId=self.client
            )
            J = np.vstack([np.asarray(lin)[:, : len(ARM_JOINTS)], 0.3 * np.asarray(ang)[:, : len(ARM_JOINTS)]])
            err = np.concatenate([e_pos, 0.3 * e_rot])
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), err)
            q = np.clip(q + np.clip(dq, -0.3, 0.3), self.lower, self.upper)
        if turn > self.orientation_tolerance_rad:
            residual = max(residual, self.tolerance_m + turn * 0.1)  # a hand turned away counts as not reached
        return q, residual

    def plan(
        self, waypoints: Sequence[np.ndarray], orientations: Sequence[Sequence[float]], start_q: np.ndarray, symmetric: bool = True
    ) -> Plan:
        """IK along `waypoints` (each seeded from the last), checking residuals and joint limits.

        With `symmetric`, the hand may also be turned half a turn about its approach axis (a
        parallel gripper closes the same way on a bar or a cup either way round): the turn that
        is tried where the hand's own way round fails, and kept for the whole path.
        The joints are put back at `start_q` afterwards: planning leaves the world as it was."""

        plan = self._plan(waypoints, orientations, start_q)
        if plan.failure is None or not symmetric:
            return plan
        half_turn = Rotation.from_rotvec([0.0, 0.0, np.pi])  # about the hand's own z (the approach axis)
        turned = self._plan(waypoints, [tuple((Rotation.from_quat(o) * half_turn).as_quat()) for o in orientations], start_q)
        if turned.failure is None or len(turned.configurations) > len(plan.configurations):
            return turned
        return plan

    def _plan(self, waypoints: Sequence[np.ndarray], orientations: Sequence[Sequence[float]], start_q: np.ndarray) -> Plan:
        configs: list[tuple[float, ...]] = []
        worst = 0.0
        q = np.asarray(start_q, dtype=float)
        failure = None
        for k, (point, orn) in enumerate(zip(waypoints, orientations)):
            if k == 0:  # the hand may have to turn about its axis: seed with the wrist turned both ways too
                tries = [self.solve(np.asarray(point, dtype=float), orn, q + np.r_[0, 0, 0, 0, 0, 0, turn]) for turn in WRIST_TURNS]
                if min(t[1] for t in tries) > self.tolerance_m:  # then from a low, stretched-out arm too
                    tries += [
                        self.solve(np.asarray(point, dtype=float), orn, np.asarray(REACH_LOW) + np.r_[0, 0, 0, 0, 0, 0, turn])
                        for turn in WRIST_TURNS
                    ]
                # of the solutions that reach, the one closest to where the arm is (the least contorted path)
                q, residual = min(
                    tries,
                    key=lambda t: (self._outside(t[0]), t[1] > 1e-3, t[1] if t[1] > 1e-3 else 0.0, float(np.abs(t[0] - start_q).sum())),
                )
            else:
                q, residual = self.solve(np.asarray(point, dtype=float), orn, q)
            worst = max(worst, residual)
            below, above = q < self.lower - self.limit_margin, q > self.upper + self.limit_margin
            if below.any() or above.any():
                j = int(np.flatnonzero(below | above)[0])
                failure = ReachFailure(
                    "joint_limits",
                    k,
                    round(worst, 5),
                    f"joint {j + 1} at {q[j]:.3f} rad outside [{self.lower[j]:.3f}, {self.upper[j]:.3f}]",
                )
                break
            if residual > self.tolerance_m:
                failure = ReachFailure("ik_residual", k, round(worst, 5), f"IK residual {residual:.3f} m at waypoint {k}")
                break
            configs.append(tuple(float(v) for v in q))
        self._set(np.asarray(start_q))
        return Plan(tuple(configs), round(worst, 6), failure)

    def _outside(self, q: np.ndarray) -> bool:
        return bool(((q < self.lower - self.limit_margin) | (q > self.upper + self.limit_margin)).any())

    # -- control -------------------------------------------------------------------------------

    def command(self, q: np.ndarray) -> None:
        """Joint position targets through the motors, within the Panda's torque and speed limits."""
        p.setJointMotorControlArray(
            self.body,
            ARM_JOINTS,
            p.POSITION_CONTROL,
            targetPositions=[float(v) for v in q],
            forces=self.max_torque.tolist(),
            positionGains=[0.3] * len(ARM_JOINTS),
            physicsClientId=self.client,
        )

    def set_fingers(self, half_gap: float, force: float) -> None:
        """Drive each finger to `half_gap` (m) with at most `force` (N; the Panda hand gives 70 N continuous)."""
        for j in FINGER_JOINTS:
            p.setJointMotorControl2(
                self.body,
                j,
                p.POSITION_CONTROL,
                targetPosition=float(half_gap),
                force=float(force),
                maxVelocity=0.1,
                physicsClientId=self.client,
            )

    def finger_gap(self) -> float:
        return float(sum(s[0] for s in p.getJointStates(self.body, FINGER_JOINTS, physicsClientId=self.client)))

    def follow(self, configurations: Sequence[Sequence[float]], steps_per_waypoint: Sequence[int], hook: StepHook | None = None) -> int:
        """Track the joint path: targets interpolated linearly between waypoints, one per tick,
        each step limited to the joints' speed limits; a ``hook`` returning True halts the arm
        there. Returns the number of simulation steps."""

        from execplain.sim.gripper import DT  # deferred: ~18 ms at import, needed only on this path

        current = self.joint_positions()
        steps = 0
        for waypoint, n in zip(configurations, steps_per_waypoint):
            goal = np.asarray(waypoint, dtype=float)
            # never command faster than the Panda's joints can turn
            n = max(int(n), int(np.ceil(float(np.max(np.abs(goal - current) / (self.max_speed * DT))))), 1)
            for i in range(1, n + 1):
                self.command(current + (goal - current) * (i / n))
                p.stepSimulation(physicsClientId=self.client)
                steps += 1
                if hook is not None and hook():
                    self.halt()
                    return steps
            current = goal
        return steps

    def hold(self, steps: int, hook: StepHook | None = None) -> int:
        """Step ``steps`` times with the targets as they are (fewer where ``hook`` stops it); the steps taken."""
        for k in range(1, steps + 1):
            p.stepSimulation(physicsClientId=self.client)
            if hook is not None and hook():
                self.halt()
                return k
        return steps

    def halt(self) -> None:
        """Stop where the arm is: its joints held at their present positions (a reflex's brakes)."""
        self.command(self.joint_positions())
