"""A floating two-finger gripper driven by a fixed constraint (stands in for the HSR's arm).

The gripper frame sits between the finger pads at mid finger length; fingers point along the
frame's +x and close along its z. Poses are (point, quaternion) pairs in the world frame.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from execplain.sim.urdf import GripperGeometry, gripper_urdf, write_urdf

__all__ = ["Gripper", "ORIENTATIONS", "SIM_HZ"]

SIM_HZ = 240
DT = 1.0 / SIM_HZ

# Gripper frame orientations (x, y, z, w) per use:
ORIENTATIONS: dict[str, tuple[float, float, float, float]] = {
    # fingers along +x, closing along z: around a horizontal bar
    "horizontal_bar": (0.0, 0.0, 0.0, 1.0),
    # rotated 90 deg about x: closing along y, around a vertical bar
    "vertical_bar": (float(np.sin(np.pi / 4)), 0.0, 0.0, float(np.cos(np.pi / 4))),
    # rotated 90 deg about y: fingers point down, closing along world x (top grasp)
    "top_down": (0.0, float(np.sin(np.pi / 4)), 0.0, float(np.cos(np.pi / 4))),
}

StepHook = Callable[[], None]


@dataclass
class Gripper:
    """A gripper body in one physics client, moved by changing its constraint's target."""

    client: int
    body: int
    constraint: int
    orientation: tuple[float, float, float, float]
    geometry: GripperGeometry
    max_force: float
    position: np.ndarray
    stiffness: float | None = None
    base_force: float = 5.0

    @classmethod
    def spawn(
        cls,
        client: int,
        position: np.ndarray,
        orientation: tuple[float, float, float, float],
        half_gap: float,
        max_force: float = 60.0,
        geometry: GripperGeometry | None = None,
        stiffness: float | None = None,
    ) -> Gripper:
        """Load the gripper at `position` with the fingers `half_gap` apart from its axis.

        With `stiffness` (N/m) the constraint pushes with at most 5 N + stiffness x tracking
        error (capped at `max_force`): a compliant arm; without, up to `max_force` at once."""
        import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

        geom = geometry or GripperGeometry()
        path = write_urdf(gripper_urdf(geom), "gripper")
        body = p.loadURDF(path, basePosition=position.tolist(), baseOrientation=orientation, physicsClientId=client)
        for joint in (0, 1):
            p.resetJointState(body, joint, half_gap, physicsClientId=client)
            p.changeDynamics(body, joint, lateralFriction=1.5, physicsClientId=client)
        cid = p.createConstraint(
            body,
            -1,
            -1,
            -1,
            p.JOINT_FIXED,
            [0, 0, 0],
            [0, 0, 0],
            position.tolist(),
            childFrameOrientation=orientation,
            physicsClientId=client,
        )
        p.changeConstraint(cid, position.tolist(), orientation, maxForce=max_force, physicsClientId=client)
        grip = cls(client, body, cid, orientation, geom, max_force, np.asarray(position, dtype=float).copy(), stiffness)
        grip.set_fingers(half_gap, force=30.0)
        return grip

    def set_fingers(self, half_gap: float, force: float) -> None:
        """Drive both fingers to `half_gap` (m) with at most `force` (N) each."""
        import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

        for joint in (0, 1):
            p.setJointMotorControl2(
                self.body,
                joint,
                p.POSITION_CONTROL,
                targetPosition=half_gap,
                force=force,
                maxVelocity=0.4,
                physicsClientId=self.client,
            )

    def lock_fingers(self, force: float, squeeze: float = 0.0) -> None:
        """Hold each finger where it stopped (minus `squeeze` m): the pair cannot drift as a
        unit, as two saturated closing motors would let it."""
        import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

        for joint in (0, 1):
            q = p.getJointState(self.body, joint, physicsClientId=self.client)[0]
            p.setJointMotorControl2(
                self.body,
                joint,
                p.POSITION_CONTROL,
                targetPosition=max(0.0, q - squeeze),
                force=force,
                maxVelocity=0.4,
                physicsClientId=self.client,
            )

    def finger_gap(self) -> float:
        """Current distance between the inner finger faces (m)."""
        import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

        return float(sum(p.getJointState(self.body, j, physicsClientId=self.client)[0] for j in (0, 1)))

    def move_to(self, target: np.ndarray, speed: float, hook: StepHook | None = None, settle_steps: int = 0) -> int:
        """Move the constraint target in a straight line at `speed` (m/s), one step per tick.

        `hook` runs after every simulation step (teacher monitoring); returns the step count.
        """
        import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

        target = np.asarray(target, dtype=float)
        start = self.position
        dist = float(np.linalg.norm(target - start))
        n = max(1, int(np.ceil(dist / (speed * DT))))
        for i in range(1, n + settle_steps + 1):
            point = start + (target - start) * min(1.0, i / n)
            force = self.max_force
            if self.stiffness is not None:
                # compliant arm: the push grows with the tracking error, like an impedance controller
                actual = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)[0]
                err = float(np.linalg.norm(point - np.asarray(actual)))
                force = min(self.max_force, self.base_force + self.stiffness * err)
            p.changeConstraint(self.constraint, point.tolist(), self.orientation, maxForce=force, physicsClientId=self.client)
            p.stepSimulation(physicsClientId=self.client)
            if hook is not None:
                hook()
        self.position = target.copy()
        return n + settle_steps

    def hold(self, steps: int, hook: StepHook | None = None) -> None:
        """Keep the current target for `steps` ticks."""
        import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

        for _ in range(steps):
            p.stepSimulation(physicsClientId=self.client)
            if hook is not None:
                hook()

    def actual_position(self) -> np.ndarray:
        import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

        return np.asarray(p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)[0])
