"""A compliant pull: the hand follows its planned line through a virtual spring (admittance control).

A Panda pulls an object the way its Cartesian impedance controllers do: the hand is not a rigid
position source but a mass-spring-damper about the reference along the pull line, so the force
the object resists with (its friction on the table, mu m g, and its inertia) holds the hand back
by about F / stiffness. That is how an object's mass and the table's friction reach where the
object ends; a rigid position-controlled hook drags any object the same distance.

The reference runs at the pull speed along the planned path (joint configurations every
centimetre); the commanded point is the reference minus the spring's deflection, mapped back to
joints by interpolating the planned configurations (the path is a straight line, planned by IK).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p

from execplain.sim.gripper import DT
from execplain.sim.panda.arm import PandaArm, StepHook

__all__ = ["Compliance", "compliant_pull", "pull_force_x"]


@dataclass(frozen=True)
class Compliance:
    """The virtual spring along the pull line: stiffness (N/m), mass (kg); damping is critical."""

    stiffness_n_per_m: float = 200.0  # franka_example_controllers' Cartesian impedance default
    mass_kg: float = 1.0

    @property
    def damping(self) -> float:
        return 2.0 * float(np.sqrt(self.stiffness_n_per_m * self.mass_kg))


def pull_force_x(client: int, robot: int, body: int) -> float:
    """The force (N) along +x that ``body`` presses on the robot with (normal forces of their contacts)."""
    return float(sum(c[9] * c[7][0] for c in p.getContactPoints(robot, body, physicsClientId=client)))


def compliant_pull(
    arm: PandaArm,
    path: Sequence[Sequence[float]],
    distance_m: float,
    speed: float,
    settle_steps: int,
    obj: int,
    compliance: Compliance,
    hook: StepHook | None = None,
) -> int:
    """Pull along ``path`` (configurations at even spacing from 0 to ``distance_m`` along -x; the
    first is where the hand is) at ``speed``, then hold the reference at the end for
    ``settle_steps``, the hand sprung throughout; ``hook`` as in PandaArm.follow. The steps taken."""

    q_path = np.asarray(path, dtype=float)
    s_path = np.linspace(0.0, distance_m, len(q_path))
    n_move = max(1, round(distance_m / (speed * DT)))
    e = v = 0.0  # the spring's deflection towards +x (m) and its rate (m/s)
    for k in range(1, n_move + settle_steps + 1):
        s_ref = distance_m * min(1.0, k / n_move)
        force = pull_force_x(arm.client, arm.body, obj)
        # semi-implicit Euler of  m e'' = F - K e - D e'
        v += DT * (force - compliance.stiffness_n_per_m * e - compliance.damping * v) / compliance.mass_kg
        e += DT * v
        s = float(np.clip(s_ref - e, 0.0, distance_m))
        q = np.array([np.interp(s, s_path, q_path[:, j]) for j in range(q_path.shape[1])])
        arm.command(q)
        p.stepSimulation(physicsClientId=arm.client)
        if hook is not None and hook():
            arm.halt()
            return k
    return n_move + settle_steps
