"""Scenes: true poses of furniture handles and of objects on a table, drawn by seeded layouts.

A scene *spec* is a frozen dataclass of true poses drawn from a numpy Generator without any
PyBullet call, so the experiment runner can derive contexts in the main process; `build_*`
turns a spec into bodies in a given physics client. A *layout* says how one kind of scene is
randomised (the scenario registry, :mod:`execplain.sim.scenarios`, gives every scenario its layout).
Robot frame = world frame: the robot stands at the origin, x points away from it, z up.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from execplain.sim.urdf import HandleGeometry, cabinet_urdf, fridge_urdf, oven_urdf, write_urdf

__all__ = [
    "PULL_DISTANCES",
    "FURNITURE",
    "HandleScene",
    "PullScene",
    "SceneSpec",
    "HandleLayout",
    "PullLayout",
    "SceneLayout",
    "BuiltHandleScene",
    "BuiltPullScene",
    "build_handle_scene",
    "build_pull_scene",
]

Vec3 = tuple[float, float, float]
Furniture = Literal["cabinet", "fridge", "oven"]
# The furniture a handle is mounted on: its URDF writer and the friction-like joint motor's force.
FURNITURE = {"cabinet": (cabinet_urdf, 6.0), "fridge": (fridge_urdf, 2.5), "oven": (oven_urdf, 2.0)}


@dataclass(frozen=True)
class HandleScene:
    """A handle on furniture: horizontal (a drawer, an oven door) or `vertical` (a fridge or a
    cabinet door); `kind` is the object's name; metres."""

    kind: str
    handle_center: Vec3  # true bar centre with the drawer/door closed
    handle: HandleGeometry = field(default_factory=HandleGeometry)
    vertical: bool = False
    furniture: Furniture = "cabinet"

    def handle_box(self) -> tuple[Vec3, Vec3]:
        """True bounding box of the handle link (bar and posts), closed furniture."""
        h = self.handle
        c = np.asarray(self.handle_center)
        half_across = h.thickness / 2
        lo = c + np.array([-half_across, 0.0, 0.0])
        hi = c + np.array([h.front_x, 0.0, 0.0])
        if self.vertical:
            lo[1:] = c[1:] + np.array([-half_across, -h.length / 2])
            hi[1:] = c[1:] + np.array([half_across, h.length / 2])
        else:
            lo[1:] = c[1:] + np.array([-h.length / 2, -half_across])
            hi[1:] = c[1:] + np.array([h.length / 2, half_across])
        return tuple(map(float, lo)), tuple(map(float, hi))  # type: ignore[return-value]


@dataclass(frozen=True)
class PullScene:
    """A cup (or another object: `object`) on a table; the goal region lies near the table edge
    (the edge faces the robot); `friction` is the object's and the table's lateral friction.

    The cup is placed on the pull line through the goal (same y), at `distance` metres
    behind the goal along x.
    """

    edge_x: float
    table_top: float
    goal_xy: tuple[float, float]
    distance: float
    goal_half_size: float = 0.035
    cup_radius: float = 0.035
    cup_height: float = 0.10
    cup_mass: float = 0.15
    object: str = "cup"
    friction: float = 0.4

    @property
    def object_position(self) -> Vec3:
        return (self.goal_xy[0] + self.distance, self.goal_xy[1], self.table_top + self.cup_height / 2)

    @property
    def goal_position(self) -> Vec3:
        return (self.goal_xy[0], self.goal_xy[1], self.table_top + self.cup_height / 2)

    @property
    def edge_distance(self) -> float:
        return self.object_position[0] - self.edge_x


SceneSpec = HandleScene | PullScene


@dataclass(frozen=True)
class HandleLayout:
    """How a handle's furniture is placed in front of the robot: the bar centre uniformly in the
    `x`, `y`, `z` ranges (m); the bar's `geometry`, with its length drawn from `length` when given."""

    z: tuple[float, float]
    vertical: bool = False
    furniture: Furniture = "cabinet"
    geometry: HandleGeometry = field(default_factory=HandleGeometry)
    length: tuple[float, float] | None = None
    x: tuple[float, float] = (0.60, 0.75)
    y: tuple[float, float] = (-0.10, 0.10)

    def sample(self, object_name: str, rng: np.random.Generator) -> HandleScene:
        """The true scene of one episode (draws x, y, z, then the length)."""
        center = (float(rng.uniform(*self.x)), float(rng.uniform(*self.y)), float(rng.uniform(*self.z)))
        geometry = self.geometry
        if self.length is not None:
            geometry = replace(geometry, length=round(float(rng.uniform(*self.length)), 4))
        return HandleScene(kind=object_name, handle_center=center, handle=geometry, vertical=self.vertical, furniture=self.furniture)


# Object-goal distances (m): the cup is put at marked spots on the pull line, as the distance
# was measured manually (paper, footnote 12). Some spots are at the goal (no pull needed, as the
# paper notes); the others lie clearly inside one qualitative mode (d_tau = 0.15 m), so the
# optimal duration is clearly short or long (t_tau = 1.5 s at PULL_SPEED).
PULL_DISTANCES: tuple[float, ...] = (0.0, 0.0, 0.04, 0.07, 0.10, 0.22, 0.26, 0.30)


@dataclass(frozen=True)
class PullLayout:
    """An object (m, kg) on a table whose edge, pull line and object-goal distance are drawn; the
    gripper grasps it at its detected centre from above."""

    cup_radius: float = 0.035
    cup_height: float = 0.10
    cup_mass: float = 0.15
    friction: float = 0.4

    def sample(self, object_name: str, rng: np.random.Generator) -> PullScene:
        """Randomise the table edge, the pull line's y and the object's distance behind the goal."""
        edge_x = float(rng.uniform(0.40, 0.50))
        y = float(rng.uniform(-0.15, 0.15))
        distance = PULL_DISTANCES[int(rng.integers(len(PULL_DISTANCES)))]
        return PullScene(
            edge_x=edge_x,
            table_top=0.72,
            goal_xy=(edge_x + 0.07, y),
            distance=round(distance, 4),
            cup_radius=self.cup_radius,
            cup_height=self.cup_height,
            cup_mass=self.cup_mass,
            object=object_name,
            friction=self.friction,
        )


SceneLayout = HandleLayout | PullLayout


@dataclass(frozen=True)
class BuiltHandleScene:
    """Body ids of a built handle scene; the joint moves the drawer or the door."""

    furniture: int
    joint: int
    handle_link: int


@dataclass(frozen=True)
class BuiltPullScene:
    table: int
    cup: int
    plane: int


def build_handle_scene(scene: HandleScene, client: int) -> BuiltHandleScene:
    """Load the scene's furniture with a friction-like joint motor; furniture is fixed-base."""
    import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

    urdf, force = FURNITURE[scene.furniture]
    path = write_urdf(urdf(scene.handle), scene.furniture)
    body = p.loadURDF(path, basePosition=scene.handle_center, useFixedBase=True, physicsClientId=client)
    # Joint friction: a zero-velocity motor with a small force (torque) resists but yields to a pull.
    p.setJointMotorControl2(body, 0, p.VELOCITY_CONTROL, targetVelocity=0.0, force=force, physicsClientId=client)
    for link in (-1, 0, 1):
        p.changeDynamics(body, link, lateralFriction=1.0, physicsClientId=client)
    return BuiltHandleScene(furniture=body, joint=0, handle_link=1)


def build_pull_scene(scene: PullScene, client: int) -> BuiltPullScene:
    """Floor plane, a box table whose near edge is at `edge_x`, a cylinder cup, a goal marker."""
    import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

    plane_col = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
    plane = p.createMultiBody(0, plane_col, physicsClientId=client)
    half = (0.40, 0.60, scene.table_top / 2)
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=(0.6, 0.45, 0.3, 1), physicsClientId=client)
    table = p.createMultiBody(0, col, vis, basePosition=(scene.edge_x + half[0], 0.0, half[2]), physicsClientId=client)
    cup_col = p.createCollisionShape(p.GEOM_CYLINDER, radius=scene.cup_radius, height=scene.cup_height, physicsClientId=client)
    cup_vis = p.createVisualShape(
        p.GEOM_CYLINDER, radius=scene.cup_radius, length=scene.cup_height, rgbaColor=(0.2, 0.4, 0.9, 1), physicsClientId=client
    )
    cup = p.createMultiBody(scene.cup_mass, cup_col, cup_vis, basePosition=scene.object_position, physicsClientId=client)
    g = scene.goal_half_size
    goal_vis = p.createVisualShape(p.GEOM_BOX, halfExtents=(g, g, 0.001), rgbaColor=(0.1, 0.8, 0.2, 1), physicsClientId=client)
    p.createMultiBody(0, -1, goal_vis, basePosition=(scene.goal_xy[0], scene.goal_xy[1], scene.table_top + 0.001), physicsClientId=client)
    p.changeDynamics(table, -1, lateralFriction=scene.friction, physicsClientId=client)
    p.changeDynamics(cup, -1, lateralFriction=scene.friction, physicsClientId=client)
    p.changeDynamics(plane, -1, lateralFriction=0.6, physicsClientId=client)
    return BuiltPullScene(table=table, cup=cup, plane=plane)
