"""The three scenes of the paper's experiments (Sec. IV, Fig. 2) and four new objects for
transfer (oven and cabinet-door handles, a mug and a bowl to pull), with seeded randomisers.

A scene *spec* is a frozen dataclass of true poses drawn from a numpy Generator without any
PyBullet call, so the experiment runner can derive contexts in the main process; `build_*`
turns a spec into bodies in a given physics client. Robot frame = world frame: the robot stands
at the origin, x points away from it, z up.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from sim.urdf import HandleGeometry, cabinet_urdf, fridge_urdf, oven_urdf, write_urdf

__all__ = [
    "SCENARIOS",
    "PAPER_SCENARIOS",
    "NEW_SCENARIOS",
    "PULL_DISTANCES",
    "Scenario",
    "HandleScene",
    "PullScene",
    "SceneSpec",
    "BuiltHandleScene",
    "BuiltPullScene",
    "sample_scene",
    "sample_handle_scene",
    "sample_pull_scene",
    "build_handle_scene",
    "build_pull_scene",
]

Scenario = Literal["drawer_handle", "fridge_handle", "pull_cup", "oven_handle", "cabinet_door_handle", "pull_mug", "pull_bowl"]
PAPER_SCENARIOS: tuple[str, ...] = ("drawer_handle", "fridge_handle", "pull_cup")
# Objects never seen in the paper: other handle sizes, heights and orientations (an oven door
# hinged at its bottom edge, a small vertical cabinet-door handle) and other tableware to pull.
NEW_SCENARIOS: tuple[str, ...] = ("oven_handle", "cabinet_door_handle", "pull_mug", "pull_bowl")
SCENARIOS: tuple[str, ...] = PAPER_SCENARIOS + NEW_SCENARIOS
HANDLE_KINDS: tuple[str, ...] = ("drawer_handle", "fridge_handle", "oven_handle", "cabinet_door_handle")

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class HandleScene:
    """A drawer or oven door (horizontal handle), a fridge or cabinet door (vertical handle); metres."""

    kind: Literal["drawer_handle", "fridge_handle", "oven_handle", "cabinet_door_handle"]
    handle_center: Vec3  # true bar centre with the drawer/door closed
    handle: HandleGeometry = field(default_factory=HandleGeometry)

    @property
    def vertical(self) -> bool:
        return self.kind in ("fridge_handle", "cabinet_door_handle")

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


def sample_handle_scene(kind: str, rng: np.random.Generator) -> HandleScene:
    """Randomise the furniture pose in front of the robot (distance, lateral offset, height)."""
    if kind == "drawer_handle":
        center = (rng.uniform(0.60, 0.75), rng.uniform(-0.10, 0.10), rng.uniform(0.55, 0.80))
    elif kind == "fridge_handle":
        center = (rng.uniform(0.60, 0.75), rng.uniform(-0.10, 0.10), rng.uniform(0.95, 1.15))
    elif kind == "oven_handle":  # a long, thicker bar low on a bottom-hinged door
        center = (rng.uniform(0.60, 0.75), rng.uniform(-0.10, 0.10), rng.uniform(0.40, 0.60))
        geometry = HandleGeometry(length=round(float(rng.uniform(0.40, 0.50)), 4), thickness=0.025, standoff=0.05, post=0.018)
        return HandleScene(kind="oven_handle", handle_center=tuple(map(float, center)), handle=geometry)  # type: ignore[arg-type]
    elif kind == "cabinet_door_handle":  # a short, thin vertical bar at counter height
        center = (rng.uniform(0.60, 0.75), rng.uniform(-0.10, 0.10), rng.uniform(0.70, 0.90))
        geometry = HandleGeometry(length=round(float(rng.uniform(0.14, 0.20)), 4), thickness=0.016, standoff=0.04, post=0.012)
        return HandleScene(kind="cabinet_door_handle", handle_center=tuple(map(float, center)), handle=geometry)  # type: ignore[arg-type]
    else:
        raise ValueError(f"sample_handle_scene: unknown handle scene {kind!r}")
    return HandleScene(kind=kind, handle_center=tuple(map(float, center)))  # type: ignore[arg-type]


# Object-goal distances (m): the cup is put at marked spots on the pull line, as the distance
# was measured manually (paper, footnote 12). Some spots are at the goal (no pull needed, as the
# paper notes); the others lie clearly inside one qualitative mode (d_tau = 0.15 m), so the
# optimal duration is clearly short or long (t_tau = 1.5 s at PULL_SPEED).
PULL_DISTANCES: tuple[float, ...] = (0.0, 0.0, 0.04, 0.07, 0.10, 0.22, 0.26, 0.30)


# The pulled objects (m, kg): the paper's cup, a heavier wider mug on a grippier table, a wide
# low bowl on a slippery one. The gripper grasps every one at its detected centre from above.
PULL_OBJECTS: dict[str, dict[str, float | str]] = {
    "pull_cup": {},
    "pull_mug": {"object": "mug", "cup_radius": 0.04, "cup_height": 0.10, "cup_mass": 0.32, "friction": 0.55},
    "pull_bowl": {"object": "bowl", "cup_radius": 0.045, "cup_height": 0.08, "cup_mass": 0.22, "friction": 0.3},
}


def sample_pull_scene(rng: np.random.Generator, scenario: str = "pull_cup") -> PullScene:
    """Randomise the table edge, the pull line's y and the object's distance behind the goal."""
    edge_x = float(rng.uniform(0.40, 0.50))
    y = float(rng.uniform(-0.15, 0.15))
    distance = PULL_DISTANCES[int(rng.integers(len(PULL_DISTANCES)))]
    return PullScene(
        edge_x=edge_x, table_top=0.72, goal_xy=(edge_x + 0.07, y), distance=round(distance, 4),
        **PULL_OBJECTS[scenario],  # type: ignore[arg-type]
    )


def sample_scene(scenario: str, rng: np.random.Generator) -> SceneSpec:
    """Draw the true scene of one episode of `scenario`."""
    if scenario in PULL_OBJECTS:
        return sample_pull_scene(rng, scenario)
    return sample_handle_scene(scenario, rng)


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
    """Load the cabinet or fridge with a friction-like joint motor; furniture is fixed-base."""
    import pybullet as p

    if scene.kind == "oven_handle":
        text, stem, force = oven_urdf(scene.handle), "oven", 2.0
    elif scene.vertical:
        text, stem, force = fridge_urdf(scene.handle), "fridge", 2.5
    else:
        text, stem, force = cabinet_urdf(scene.handle), "cabinet", 6.0
    path = write_urdf(text, stem)
    body = p.loadURDF(path, basePosition=scene.handle_center, useFixedBase=True, physicsClientId=client)
    # Joint friction: a zero-velocity motor with a small force (torque) resists but yields to a pull.
    p.setJointMotorControl2(body, 0, p.VELOCITY_CONTROL, targetVelocity=0.0, force=force, physicsClientId=client)
    for link in (-1, 0, 1):
        p.changeDynamics(body, link, lateralFriction=1.0, physicsClientId=client)
    return BuiltHandleScene(furniture=body, joint=0, handle_link=1)


def build_pull_scene(scene: PullScene, client: int) -> BuiltPullScene:
    """Floor plane, a box table whose near edge is at `edge_x`, a cylinder cup, a goal marker."""
    import pybullet as p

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
    goal_vis = p.createVisualShape(
        p.GEOM_BOX, halfExtents=(g, g, 0.001), rgbaColor=(0.1, 0.8, 0.2, 1), physicsClientId=client
    )
    p.createMultiBody(0, -1, goal_vis, basePosition=(scene.goal_xy[0], scene.goal_xy[1], scene.table_top + 0.001), physicsClientId=client)
    p.changeDynamics(table, -1, lateralFriction=scene.friction, physicsClientId=client)
    p.changeDynamics(cup, -1, lateralFriction=scene.friction, physicsClientId=client)
    p.changeDynamics(plane, -1, lateralFriction=0.6, physicsClientId=client)
    return BuiltPullScene(table=table, cup=cup, plane=plane)
