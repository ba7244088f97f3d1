"""The panda world: a Panda on a mobile base that stopped in front of the furniture or table.

A `PandaScene` is the floating world's scene spec (the same furniture, the same draws) plus where
the base stopped and the seed of the head camera's calibration error, all drawn from a stream of
their own, so the floating world's scenes stay exactly as they are. `PandaWorld` holds one
physics client per process with the arm loaded once; `stage` removes the last scene's bodies,
puts the arm back home and builds the next scene, so an episode does not depend on the ones
that ran before it in the same process.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pybullet as p

from execplain.sim.gripper import DT
from execplain.sim.panda.arm import HOME, PandaArm
from execplain.sim.panda.camera import CameraPose
from execplain.sim.scenes import (
    BuiltHandleScene,
    BuiltPullScene,
    HandleScene,
    PullScene,
    SceneSpec,
    build_handle_scene,
    build_pull_scene,
)
from execplain.sim.urdf import FRIDGE_DOOR_WIDTH, FRIDGE_HANDLE_EDGE, OVEN_DOOR_HEIGHT, OVEN_HANDLE_TOP
from execplain.sim.world import SOLVER_ITERATIONS, connect

__all__ = ["BasePose", "PandaScene", "PandaWorld", "handle_axis_from_scene", "panda_scene", "sample_base"]

Vec3 = tuple[float, float, float]

# Height of the arm's base above the target it works at (a torso lift, as on the HSR), per grasp
# orientation: the band where the Panda reaches that orientation over the whole approach.
LIFT_BELOW_TARGET = {"horizontal": 0.50, "vertical": 0.60, "top_down": 0.33}
LIFT_RANGE = (0.15, 0.80)  # m: the arm's base height between the lowest and highest torso lift
HEAD_ABOVE_BASE = 0.75  # m: the head camera on the mast, above the parked arm
HEAD_BEHIND_BASE = 0.20


@dataclass(frozen=True)
class BasePose:
    """Where the mobile base stopped: the arm's base point (world, m) and heading (rad)."""

    position: Vec3
    yaw: float

    def quaternion(self) -> tuple[float, float, float, float]:
        return (0.0, 0.0, float(np.sin(self.yaw / 2)), float(np.cos(self.yaw / 2)))

    def head_eye(self) -> Vec3:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        x, y, z = self.position
        return (float(x - HEAD_BEHIND_BASE * c), float(y - HEAD_BEHIND_BASE * s), float(z + HEAD_ABOVE_BASE))


@dataclass(frozen=True)
class PandaScene:
    """A floating-world scene spec with the robot's stop and the camera calibration seed."""

    scene: SceneSpec
    base: BasePose
    calibration_seed: int

    def camera_pose(self) -> CameraPose:
        """The head camera looks at the handle, or at the middle of the object's pull line."""
        if isinstance(self.scene, HandleScene):
            target = self.scene.handle_center
        else:
            s = self.scene
            target = ((s.object_position[0] + s.goal_position[0]) / 2, s.goal_xy[1], s.table_top)
        return CameraPose(self.base.head_eye(), tuple(float(v) for v in target))  # type: ignore[arg-type]


def sample_base(scene: SceneSpec, rng: np.random.Generator) -> BasePose:
    """A mobile base's stop: nominal pose per scene plus the navigation error (x, y +-3 cm, yaw +-3 deg)."""
    jitter = rng.uniform(-1.0, 1.0, 3) * np.array([0.03, 0.03, np.radians(3.0)])
    lift = rng.uniform(-0.02, 0.02)
    if isinstance(scene, HandleScene):
        x = scene.handle_center[0] - 0.70  # stops 70 cm short of the handle, facing it
        y = scene.handle_center[1]
        z = scene.handle_center[2] - LIFT_BELOW_TARGET["vertical" if scene.vertical else "horizontal"]
    else:
        x = scene.edge_x - 0.25  # just short of the table edge
        y = scene.goal_xy[1]
        z = scene.table_top + scene.cup_height / 2 - LIFT_BELOW_TARGET["top_down"]
    z = float(np.clip(z + lift, *LIFT_RANGE))
    return BasePose((float(x + jitter[0]), float(y + jitter[1]), z), float(jitter[2]))


def panda_scene(scene: SceneSpec, rng: np.random.Generator | np.random.SeedSequence) -> PandaScene:
    """The panda world's scene for a floating-world `scene`: the base stop and the calibration
    seed drawn from `rng` (a generator, or a seed sequence for one)."""
    rng = np.random.default_rng(rng) if isinstance(rng, np.random.SeedSequence) else rng
    base = sample_base(scene, rng)
    return PandaScene(scene, base, int(rng.integers(2**32)))


def handle_axis_from_scene(scene: HandleScene) -> tuple[str, np.ndarray, np.ndarray]:
    """How the handle moves: ("prismatic", axis, origin) for a drawer, ("revolute", axis, hinge
    point) for a door (world frame), as the robot knows it from the furniture's model."""

    c = np.asarray(scene.handle_center, dtype=float)
    fx = scene.handle.front_x
    if scene.furniture == "cabinet":
        return "prismatic", np.array([-1.0, 0.0, 0.0]), c
    if scene.furniture == "oven":
        return "revolute", np.array([0.0, -1.0, 0.0]), c + np.array([fx + 0.03, 0.0, -(OVEN_DOOR_HEIGHT - OVEN_HANDLE_TOP)])
    return "revolute", np.array([0.0, 0.0, 1.0]), c + np.array([fx + 0.03, -(FRIDGE_DOOR_WIDTH - FRIDGE_HANDLE_EDGE), 0.0])


class PandaWorld:
    """One process's client with the Panda loaded once; scenes come and go around it."""

    _by_pid: ClassVar[dict[int, PandaWorld]] = {}

    def __init__(self, client: int) -> None:
        self.client = client
        p.resetSimulation(physicsClientId=client)
        p.setPhysicsEngineParameter(
            fixedTimeStep=DT, numSolverIterations=SOLVER_ITERATIONS, numSubSteps=0, deterministicOverlappingPairs=1, physicsClientId=client
        )
        self.arm = PandaArm.load(client, (0.0, 0.0, 0.5), (0.0, 0.0, 0.0, 1.0))
        self.scene_bodies: list[int] = []

    @classmethod
    def for_process(cls) -> PandaWorld:
        """This process's world (its own DIRECT client, not the floating world's)."""
        pid = os.getpid()
        world = cls._by_pid.get(pid)
        if world is None or not p.isConnected(physicsClientId=world.client):
            world = cls(connect())
            cls._by_pid[pid] = world
        return world

    def clear(self) -> None:
        for body in reversed(self.scene_bodies):
            p.removeBody(body, physicsClientId=self.client)
        self.scene_bodies = []

    def stage(self, pscene: PandaScene, q: tuple[float, ...] = HOME) -> BuiltHandleScene | BuiltPullScene:
        """Remove the last scene, put the arm at `q` on this scene's base stop, build this scene."""
        self.clear()
        handle = isinstance(pscene.scene, HandleScene)
        # the furniture needs no gravity (an oven door would fall open); the arm is gravity-compensated either way
        p.setGravity(0.0, 0.0, 0.0 if handle else -9.81, physicsClientId=self.client)
        self.arm.reset(pscene.base.position, pscene.base.quaternion(), q=q)
        before = p.getNumBodies(physicsClientId=self.client)
        built: BuiltHandleScene | BuiltPullScene
        if isinstance(pscene.scene, HandleScene):
            built = build_handle_scene(pscene.scene, self.client)
        else:
            assert isinstance(pscene.scene, PullScene)
            built = build_pull_scene(pscene.scene, self.client)
        ids = [p.getBodyUniqueId(i, physicsClientId=self.client) for i in range(p.getNumBodies(physicsClientId=self.client))]
        self.scene_bodies = sorted(b for b in ids if b != self.arm.body)
        assert len(self.scene_bodies) == p.getNumBodies(physicsClientId=self.client) - 1 and before == 1
        return built
