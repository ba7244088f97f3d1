"""The scenario registry: every simulated scenario by name, and the worlds it can run in.

A *scenario* is what the robot is asked to do, whatever the world: the action (a spec name), the
object, the scene layout (true poses drawn from a seeded generator), the training sampler of
Algorithm 1 (with the frame in which its distribution is the same in every context), the plots,
and the scenarios a transferred model may come from. A *world* is how a scene is built, perceived
and executed: ``panda`` (the default) is a Franka Panda that must reach and a head camera that
must see; ``floating`` is the paper's setting (a floating gripper, an estimated handle box). A
world is one more entry of WORLDS, not a copy of every scenario.

The CLI's choices, the REST schema's enums, the simulation, the dashboard (``GET
/v1/sim/scenarios``) and the tests all read SCENARIOS; adding a scenario is one entry below.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np

from execplain.rules.errors import InputError
from execplain.rules.spec import load_action
from execplain.sim.executors import PULL_SPEED, Episode, execute_grasp, execute_pull
from execplain.sim.perception import estimate_handle, estimate_pull
from execplain.sim.scenes import HandleLayout, HandleScene, PullLayout, PullScene, SceneLayout, SceneSpec
from execplain.sim.urdf import HandleGeometry

__all__ = [
    "Scenario",
    "ScenarioPlots",
    "TrainingSampler",
    "GraspTraining",
    "GraspWithinAndAround",
    "PullTraining",
    "World",
    "SCENARIOS",
    "SCENARIO_NAMES",
    "PAPER_SCENARIOS",
    "NEW_SCENARIOS",
    "WORLDS",
    "WORLD_NAMES",
    "DEFAULT_WORLD",
    "scenario",
    "world",
]


class TrainingSampler(Protocol):
    """selectExecutionParameters() of Algorithm 1 before any learning (uses the context only)."""

    def parameters(self, context: Mapping[str, Any], rng: np.random.Generator) -> dict[str, float]:
        """One execution's parameters (the random protocol's stream)."""
        ...

    def candidates(self, context: Mapping[str, Any], rng: np.random.Generator, n: int, front_margin: float = 0.0) -> np.ndarray:
        """n draws (n, p) of the same distribution at once (active acquisition's candidates)."""
        ...

    def frame(self, feature_names: Sequence[str], X: np.ndarray) -> np.ndarray:
        """Features X (n, w) in the sampler's own frame, where its distribution is context-free."""
        ...


@dataclass(frozen=True)
class GraspTraining:
    """Grasp points "within and around the bounding box of the detected handle" (paper): x from
    `front_reach` m in front of the box to its centre (the approach side), y and z around the
    centre with spreads `spread` x the box's half extents, clipped 5 cm outside the box.

    The offsets are already relative to the box, so the sampler's frame is the features' own."""

    front_reach: float = 0.13
    spread: float = 0.6

    def _half(self, context: Mapping[str, Any]) -> np.ndarray:
        return (np.asarray(context["handle_max"], dtype=float) - np.asarray(context["handle_min"], dtype=float)) / 2

    def parameters(self, context: Mapping[str, Any], rng: np.random.Generator) -> dict[str, float]:
        half = self._half(context)
        dx = rng.uniform(-half[0] - self.front_reach, 0.0)
        dy, dz = rng.normal(0.0, self.spread * half[1:])
        dy, dz = np.clip([dy, dz], -(half[1:] + 0.05), half[1:] + 0.05)
        return {"dx": round(float(dx), 5), "dy": round(float(dy), 5), "dz": round(float(dz), 5)}

    def candidates(self, context: Mapping[str, Any], rng: np.random.Generator, n: int, front_margin: float = 0.0) -> np.ndarray:
        """``front_margin`` (m) widens dx's range towards the robot (0: the sampler's own support)."""
        half = self._half(context)
        dx = rng.uniform(-half[0] - self.front_reach - front_margin, 0.0, n)
        dyz = np.clip(rng.normal(0.0, 1.0, (n, 2)) * (self.spread * half[1:]), -(half[1:] + 0.05), half[1:] + 0.05)
        return np.column_stack([dx, dyz])

    def frame(self, feature_names: Sequence[str], X: np.ndarray) -> np.ndarray:
        return X


@dataclass(frozen=True)
class GraspWithinAndAround:
    """Grasp points "within and around the bounding box of the detected handle" (paper) along every
    axis: x from `front_reach` m in front of the box, through it and its centre, to `back_reach` m
    past its back face (where the hand meets the furniture: going too far happens, as it did on the
    paper's robot); y and z as GraspTraining's. The sampler of a world whose box is measured by a
    camera (within 1-2 cm of the bar), where working grasps may lie behind the estimated centre.

    The offsets are already relative to the box, so the sampler's frame is the features' own."""

    front_reach: float = 0.13
    back_reach: float = 0.03
    spread: float = 0.6

    def _half(self, context: Mapping[str, Any]) -> np.ndarray:
        return (np.asarray(context["handle_max"], dtype=float) - np.asarray(context["handle_min"], dtype=float)) / 2

    def parameters(self, context: Mapping[str, Any], rng: np.random.Generator) -> dict[str, float]:
        dx, dy, dz = self.candidates(context, rng, 1)[0]
        return {"dx": round(float(dx), 5), "dy": round(float(dy), 5), "dz": round(float(dz), 5)}

    def candidates(self, context: Mapping[str, Any], rng: np.random.Generator, n: int, front_margin: float = 0.0) -> np.ndarray:
        """``front_margin`` (m) widens dx's range towards the robot (0: the sampler's own support)."""
        half = self._half(context)
        dx = rng.uniform(-half[0] - self.front_reach - front_margin, half[0] + self.back_reach, n)
        dyz = np.clip(rng.normal(0.0, 1.0, (n, 2)) * (self.spread * half[1:]), -(half[1:] + 0.05), half[1:] + 0.05)
        return np.column_stack([dx, dyz])

    def frame(self, feature_names: Sequence[str], X: np.ndarray) -> np.ndarray:
        return X


@dataclass(frozen=True)
class PullTraining:
    """Pull durations "around the theoretically optimal value" (paper): uniform within
    `duration_spread` s of the nominal pull time max(0, rel_x) / `speed`, never negative.

    Its frame is a pull's duration as the offset from that nominal time."""

    duration_spread: float = 1.0
    speed: float = PULL_SPEED

    def _nominal(self, context: Mapping[str, Any]) -> float:
        return max(0.0, context["object_position"][0] - context["goal_position"][0]) / self.speed

    def parameters(self, context: Mapping[str, Any], rng: np.random.Generator) -> dict[str, float]:
        spread = self.duration_spread
        return {"duration": round(float(max(0.0, self._nominal(context) + rng.uniform(-spread, spread))), 4)}

    def candidates(self, context: Mapping[str, Any], rng: np.random.Generator, n: int, front_margin: float = 0.0) -> np.ndarray:
        spread = self.duration_spread
        return np.maximum(0.0, self._nominal(context) + rng.uniform(-spread, spread, n))[:, None]

    def frame(self, feature_names: Sequence[str], X: np.ndarray) -> np.ndarray:
        names = list(feature_names)
        if "duration" not in names:  # F's features already hold the offset (a mixed feature such as duration_offset)
            return np.array(X, dtype=float)
        rel_x, duration = names.index("rel_x"), names.index("duration")
        out = np.array(X, dtype=float)
        out[:, duration] = X[:, duration] - np.maximum(0.0, X[:, rel_x]) / self.speed
        return out


@dataclass(frozen=True)
class ScenarioPlots:
    """The experiment's pictures: the training plot's file (Fig. 3 or Fig. 4) and title, and what
    the results table counts."""

    figure: str
    title: str
    table: str

    @classmethod
    def grasp(cls, furniture: str) -> ScenarioPlots:
        """Fig. 3 for a handle grasp on ``furniture`` (e.g. "cabinet door")."""
        return cls("fig3_grasp.png", f"{furniture.capitalize()} handle: gripper offsets from the estimate", f"{furniture} handle grasps")

    @classmethod
    def pull(cls, object_name: str) -> ScenarioPlots:
        """Fig. 4 for pulling ``object_name``."""
        return cls("fig4_pull.png", f"Object pulling ({object_name}): training experiences", "object pulls")


@dataclass(frozen=True)
class Scenario:
    """One named scenario: action, object, scene layout, training sampler, plots, transfer sources."""

    name: str
    action: str
    object: str
    scene: SceneLayout
    training: TrainingSampler
    plots: ScenarioPlots
    paper: bool = False  # one of the paper's three scenarios (Sec. IV)
    sources: tuple[str, ...] = ()  # scenarios whose models a transfer to this one starts from
    description: str = ""

    def sample_scene(self, rng: np.random.Generator) -> SceneSpec:
        """The true scene of one episode (no physics)."""
        return self.scene.sample(self.object, rng)

    def spec(self) -> Any:
        """The action spec (rules.spec.ActionSpec) of this scenario's action."""
        return load_action(self.action)

    def frame(self, X: np.ndarray) -> np.ndarray:
        """Features X = g(E) (n, w) in the training sampler's frame (see TrainingSampler.frame)."""
        return self.training.frame([f.name for f in self.spec().features], X)

    def training_in(self, world_name: str) -> TrainingSampler:
        """The teacher's sampler of this scenario in ``world_name``: the world's own for the action, if it has one."""
        return world(world_name).training.get(self.action, self.training)

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "action": self.action,
            "object": self.object,
            "paper": self.paper,
            "sources": list(self.sources),
            "description": self.description,
        }


Perceive = Callable[[SceneSpec, np.random.Generator], dict[str, Any]]
# A world whose robot must look before it acts turns the true scene into what its trials carry
# (the scene as built there, what the sensors returned) and the learner's context.
Prepare = Callable[[SceneSpec, np.random.Generator], tuple[Any, dict[str, Any]]]
Execute = Callable[[Any, dict[str, Any], dict[str, float], int, "str | Path | None"], Episode]


@dataclass(frozen=True)
class World:
    """How scenes are built, perceived and executed; per action, what the learner sees
    (``perceive(scene, rng) -> context``) and how it is done (``execute(scene, context,
    parameters, seed, snapshot_path) -> Episode``)."""

    name: str
    description: str
    perceive: Mapping[str, Perceive] = field(default_factory=dict)
    execute: Mapping[str, Execute] = field(default_factory=dict)

    prepare: Mapping[str, Prepare] = field(default_factory=dict)
    # per action, the teacher's sampler where this world's perception needs its own (else the scenario's)
    training: Mapping[str, TrainingSampler] = field(default_factory=dict)

    def perceive_scene(self, action: str, scene: SceneSpec, rng: np.random.Generator) -> dict[str, Any]:
        return self.prepare_scene(action, scene, rng)[1]

    def prepare_scene(self, action: str, scene: SceneSpec, rng: np.random.Generator) -> tuple[Any, dict[str, Any]]:
        """What a trial of this world carries for ``scene`` (the scene itself unless the world
        has a ``prepare``), and the context the learner sees."""
        action = self._check(action)
        if action in self.prepare:
            return self.prepare[action](scene, rng)
        return scene, self.perceive[action](scene, rng)

    def execute_trial(
        self,
        action: str,
        scene: Any,
        context: dict[str, Any],
        parameters: dict[str, float],
        seed: int,
        snapshot_path: str | Path | None = None,
    ) -> Episode:
        return self.execute[self._check(action)](scene, context, parameters, seed, snapshot_path)

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "description": self.description, "actions": sorted(self.execute), "default": self.name == DEFAULT_WORLD}

    def _check(self, action: str) -> str:
        if action not in self.execute or (action not in self.perceive and action not in self.prepare):
            raise InputError(
                f"world {self.name!r} cannot execute action {action!r}; it executes {', '.join(sorted(self.execute))}", field="world"
            )
        return action


def _perceive_handle(scene: SceneSpec, rng: np.random.Generator) -> dict[str, Any]:
    assert isinstance(scene, HandleScene)
    return estimate_handle(scene, rng)


def _perceive_pull(scene: SceneSpec, rng: np.random.Generator) -> dict[str, Any]:
    assert isinstance(scene, PullScene)
    return estimate_pull(scene)


def _execute_grasp(
    scene: SceneSpec, context: dict[str, Any], parameters: dict[str, float], seed: int, snapshot_path: str | Path | None
) -> Episode:
    assert isinstance(scene, HandleScene)
    return execute_grasp(scene, context, parameters, seed=seed, snapshot_path=snapshot_path)


def _execute_pull(
    scene: SceneSpec, context: dict[str, Any], parameters: dict[str, float], seed: int, snapshot_path: str | Path | None
) -> Episode:
    assert isinstance(scene, PullScene)
    return execute_pull(scene, context, parameters, seed=seed, snapshot_path=snapshot_path)


def _prepare_panda(scene: SceneSpec, rng: np.random.Generator) -> tuple[Any, dict[str, Any]]:
    from execplain.sim.panda.protocol import prepare  # deferred: ~292 ms at import, needed only on this path

    return prepare(scene, rng)


def _execute_panda(
    scene: Any, context: dict[str, Any], parameters: dict[str, float], seed: int, snapshot_path: str | Path | None
) -> Episode:
    from execplain.sim.panda.protocol import execute  # deferred: ~280 ms at import, needed only on this path

    return execute(scene, context, parameters, seed, snapshot_path)


def _registry(entries: Sequence[Any]) -> Mapping[str, Any]:
    table = {e.name: e for e in entries}
    assert len(table) == len(entries), "duplicate names in a registry"
    return MappingProxyType(table)


WORLDS: Mapping[str, World] = _registry(
    [
        World(
            "floating",
            "a floating gripper moved by constraints; the handle box is estimated with a depth bias (the paper's setting)",
            perceive={"grasp_handle": _perceive_handle, "pull": _perceive_pull},
            execute={"grasp_handle": _execute_grasp, "pull": _execute_pull},
        ),
        World(
            "panda",
            "a Franka Panda on a mobile base that must reach (IK through joint limits) and a head RGB-D camera that must "
            "see (the handle box from its back-projected, noisy points)",
            prepare={"grasp_handle": _prepare_panda, "pull": _prepare_panda},
            execute={"grasp_handle": _execute_panda, "pull": _execute_panda},
            training={"grasp_handle": GraspWithinAndAround()},
        ),
    ]
)
WORLD_NAMES: tuple[str, ...] = tuple(WORLDS)
# The world a caller that names none gets: the robot that must reach and see. ``floating`` stays
# the paper's setting, byte for byte, for whoever names it (the golden figures and the tables
# measured in it do).
DEFAULT_WORLD = "panda"

_GRASP = GraspTraining()
_PULL = PullTraining()

SCENARIOS: Mapping[str, Scenario] = _registry(
    [
        # The paper's scenarios (Sec. IV, Fig. 2).
        Scenario(
            "drawer_handle",
            "grasp_handle",
            "drawer_handle",
            HandleLayout(z=(0.55, 0.80)),
            _GRASP,
            ScenarioPlots.grasp("drawer"),
            paper=True,
            sources=("fridge_handle",),
            description="a horizontal bar on a drawer",
        ),
        Scenario(
            "fridge_handle",
            "grasp_handle",
            "fridge_handle",
            HandleLayout(z=(0.95, 1.15), vertical=True, furniture="fridge"),
            _GRASP,
            ScenarioPlots.grasp("fridge"),
            paper=True,
            sources=("drawer_handle",),
            description="a vertical bar on a fridge door",
        ),
        Scenario(
            "pull_cup",
            "pull",
            "cup",
            PullLayout(),
            _PULL,
            ScenarioPlots.pull("cup"),
            paper=True,
            sources=("pull_mug", "pull_bowl"),
            description="a cup pulled to a goal region near the table edge",
        ),
        # Objects never seen in the paper: other handle sizes, heights and orientations, other tableware to pull.
        Scenario(
            "oven_handle",
            "grasp_handle",
            "oven_handle",
            HandleLayout(
                z=(0.40, 0.60), furniture="oven", geometry=HandleGeometry(thickness=0.025, standoff=0.05, post=0.018), length=(0.40, 0.50)
            ),
            _GRASP,
            ScenarioPlots.grasp("oven"),
            sources=("drawer_handle", "fridge_handle"),
            description="a long, thicker bar low on a bottom-hinged door",
        ),
        Scenario(
            "cabinet_door_handle",
            "grasp_handle",
            "cabinet_door_handle",
            HandleLayout(
                z=(0.70, 0.90),
                vertical=True,
                furniture="fridge",
                geometry=HandleGeometry(thickness=0.016, standoff=0.04, post=0.012),
                length=(0.14, 0.20),
            ),
            _GRASP,
            ScenarioPlots.grasp("cabinet door"),
            sources=("drawer_handle", "fridge_handle"),
            description="a short, thin vertical bar at counter height",
        ),
        Scenario(
            "pull_mug",
            "pull",
            "mug",
            PullLayout(cup_radius=0.04, cup_height=0.10, cup_mass=0.32, friction=0.55),
            _PULL,
            ScenarioPlots.pull("mug"),
            sources=("pull_cup",),
            description="a heavier, wider mug on a grippier table",
        ),
        Scenario(
            "pull_bowl",
            "pull",
            "bowl",
            PullLayout(cup_radius=0.045, cup_height=0.08, cup_mass=0.22, friction=0.3),
            _PULL,
            ScenarioPlots.pull("bowl"),
            sources=("pull_cup",),
            description="a wide, low bowl on a slippery table",
        ),
    ]
)
SCENARIO_NAMES: tuple[str, ...] = tuple(SCENARIOS)
PAPER_SCENARIOS: tuple[str, ...] = tuple(n for n, s in SCENARIOS.items() if s.paper)
NEW_SCENARIOS: tuple[str, ...] = tuple(n for n, s in SCENARIOS.items() if not s.paper)


def scenario(name: str, field_name: str = "scenario") -> Scenario:
    """The registered scenario ``name``; an InputError naming ``field_name`` if there is none."""
    try:
        return SCENARIOS[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown scenario {name!r}; expected one of {', '.join(SCENARIO_NAMES)}", field=field_name) from None


def world(name: str, field_name: str = "world") -> World:
    """The registered world ``name``; an InputError naming ``field_name`` if there is none."""
    try:
        return WORLDS[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown world {name!r}; expected one of {', '.join(WORLD_NAMES)}", field=field_name) from None
