"""The paper's experimental protocol as pure functions of seeds (Sec. IV).

Every episode draws from its own generator seeded by (experiment seed, phase, index) through
numpy's SeedSequence, so an episode's scene, estimate and parameters do not depend on which
worker runs it or in which order: results are identical for any number of workers.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sim.executors import PULL_SPEED, Episode, execute_grasp, execute_pull
from sim.perception import estimate_handle, estimate_pull
from sim.scenes import SCENARIOS, HandleScene, PullScene, SceneSpec, sample_scene

__all__ = [
    "ACTIONS",
    "OBJECTS",
    "PHASES",
    "Trial",
    "episode_seed",
    "episode_rng",
    "prepare_scene",
    "training_parameters",
    "make_trial",
    "run_trial",
]

ACTIONS: dict[str, str] = {"drawer_handle": "grasp_handle", "fridge_handle": "grasp_handle", "pull_cup": "pull",
                           "oven_handle": "grasp_handle", "cabinet_door_handle": "grasp_handle", "pull_mug": "pull", "pull_bowl": "pull"}
OBJECTS: dict[str, str] = {"drawer_handle": "drawer_handle", "fridge_handle": "fridge_handle", "pull_cup": "cup",
                           "oven_handle": "oven_handle", "cabinet_door_handle": "cabinet_door_handle", "pull_mug": "mug", "pull_bowl": "bowl"}
# Stable ids: scenes of the training and evaluation phases, then one parameter stream per method.
# "sample" seeds Algorithm 2 in both R- and R+ (common random numbers): the two variants then
# differ only where verification rejected a candidate.
PHASES: dict[str, int] = {"train": 0, "eval": 1, "before": 2, "r_minus": 3, "r_plus": 4, "sample": 5, "guided": 6, "transfer": 7}


@dataclass(frozen=True)
class Trial:
    """One episode to execute: true scene (hidden from the learner), context, parameters."""

    scenario: str
    phase: str
    index: int
    seed: int
    scene: SceneSpec
    context: dict[str, Any]
    parameters: dict[str, float]
    snapshot: str | None = None


def _check_scenario(scenario: str) -> None:
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; expected one of {', '.join(SCENARIOS)}")


def episode_seed(seed: int, phase: str, index: int) -> int:
    """A 32-bit seed for episode `index` of `phase` of the experiment seeded `seed`."""
    return int(np.random.SeedSequence([int(seed), PHASES[phase], int(index)]).generate_state(1)[0])


def episode_rng(seed: int, phase: str, index: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), PHASES[phase], int(index)]))


def prepare_scene(scenario: str, seed: int, phase: str, index: int) -> tuple[SceneSpec, dict[str, Any]]:
    """The true scene and the perceived context of one episode (no physics involved)."""
    _check_scenario(scenario)
    rng = episode_rng(seed, phase, index)
    scene = sample_scene(scenario, rng)
    if isinstance(scene, PullScene):
        return scene, estimate_pull(scene)
    return scene, estimate_handle(scene, rng)


# Training sampler for grasps (paper: "grasp points within and around the bounding box of the
# detected handle"): x from well in front of the box to its centre (the approach side),
# y and z around the centre with spreads proportional to the box's extent.
GRASP_FRONT_REACH = 0.13
GRASP_SPREAD = 0.6
# Training sampler for pulls (paper: "pulling durations around the theoretically optimal value").
PULL_DURATION_SPREAD = 1.0


def training_parameters(scenario: str, context: dict[str, Any], rng: np.random.Generator) -> dict[str, float]:
    """selectExecutionParameters() of Algorithm 1 before any learning; uses the context only."""
    _check_scenario(scenario)
    if ACTIONS[scenario] == "pull":
        rel_x = context["object_position"][0] - context["goal_position"][0]
        optimal = max(0.0, rel_x) / PULL_SPEED
        return {"duration": round(float(max(0.0, optimal + rng.uniform(-PULL_DURATION_SPREAD, PULL_DURATION_SPREAD))), 4)}
    half = (np.asarray(context["handle_max"]) - np.asarray(context["handle_min"])) / 2
    dx = rng.uniform(-half[0] - GRASP_FRONT_REACH, 0.0)
    dy, dz = rng.normal(0.0, GRASP_SPREAD * half[1:])
    dy, dz = np.clip([dy, dz], -(half[1:] + 0.05), half[1:] + 0.05)
    return {"dx": round(float(dx), 5), "dy": round(float(dy), 5), "dz": round(float(dz), 5)}


def make_trial(
    scenario: str, seed: int, phase: str, index: int, parameters: dict[str, float] | None = None,
    scene_phase: str | None = None, snapshot: str | Path | None = None,
) -> Trial:
    """A trial on the scene of (`scene_phase` or `phase`, index); parameters default to the
    training sampler drawn from the `phase` stream."""
    scene, context = prepare_scene(scenario, seed, scene_phase or phase, index)
    if parameters is None:
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), PHASES[phase], int(index), 1]))
        parameters = training_parameters(scenario, context, rng)
    # The episode seed (executor noise) follows the scene, so the methods meet identical worlds.
    return Trial(scenario, phase, index, episode_seed(seed, scene_phase or phase, index), scene, context, parameters,
                 None if snapshot is None else str(snapshot))


def run_trial(trial: Trial) -> Episode:
    """Execute one trial in this process's physics client (worker entry point)."""
    if isinstance(trial.scene, HandleScene):
        return execute_grasp(trial.scene, trial.context, trial.parameters, seed=trial.seed, snapshot_path=trial.snapshot)
    return execute_pull(trial.scene, trial.context, trial.parameters, seed=trial.seed, snapshot_path=trial.snapshot)


