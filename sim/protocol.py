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

from execplain.sim.executors import Episode
from execplain.sim.scenarios import DEFAULT_WORLD
from execplain.sim.scenarios import scenario as get_scenario
from execplain.sim.scenarios import world as get_world
from execplain.sim.scenes import SceneSpec

__all__ = [
    "PHASES",
    "ACQUISITIONS",
    "Trial",
    "episode_seed",
    "episode_rng",
    "prepare_scene",
    "training_parameters",
    "make_trial",
    "run_trial",
]

# Stable ids: scenes of the training and evaluation phases, then one parameter stream per method.
# "sample" seeds Algorithm 2 in both R- and R+ (common random numbers): the two variants then
# differ only where verification rejected a candidate.
ACQUISITIONS: tuple[str, ...] = ("random", "active")  # how training executions are chosen (sim.active)
PHASES: dict[str, int] = {"train": 0, "eval": 1, "before": 2, "r_minus": 3, "r_plus": 4, "sample": 5, "guided": 6, "transfer": 7}


@dataclass(frozen=True)
class Trial:
    """One episode to execute: true scene (hidden from the learner; in a world that perceives
    with sensors, the scene as built there and what they returned), context, parameters."""

    scenario: str
    phase: str
    index: int
    seed: int
    scene: SceneSpec | Any
    context: dict[str, Any]
    parameters: dict[str, float]
    snapshot: str | None = None
    world: str = DEFAULT_WORLD


def episode_seed(seed: int, phase: str, index: int) -> int:
    """A 32-bit seed for episode `index` of `phase` of the experiment seeded `seed`."""
    return int(np.random.SeedSequence([int(seed), PHASES[phase], int(index)]).generate_state(1)[0])


def episode_rng(seed: int, phase: str, index: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), PHASES[phase], int(index)]))


def prepare_scene(scenario: str, seed: int, phase: str, index: int, world: str = DEFAULT_WORLD) -> tuple[Any, dict[str, Any]]:
    """The scene of one episode as `world`'s trials carry it (the true scene spec in the floating
    world; no physics involved there) and the context `world` perceives."""
    entry = get_scenario(scenario)
    rng = episode_rng(seed, phase, index)
    scene = entry.sample_scene(rng)
    return get_world(world).prepare_scene(entry.action, scene, rng)


def training_parameters(scenario: str, context: dict[str, Any], rng: np.random.Generator, world: str = DEFAULT_WORLD) -> dict[str, float]:
    """selectExecutionParameters() of Algorithm 1 before any learning: the scenario's training
    sampler in `world` (a world may bring its own, e.g. the panda world's grasp teacher)."""
    return get_scenario(scenario).training_in(world).parameters(context, rng)


def make_trial(
    scenario: str,
    seed: int,
    phase: str,
    index: int,
    parameters: dict[str, float] | None = None,
    scene_phase: str | None = None,
    snapshot: str | Path | None = None,
    world: str = DEFAULT_WORLD,
) -> Trial:
    """A trial on the scene of (`scene_phase` or `phase`, index) in `world`; parameters default
    to the training sampler drawn from the `phase` stream."""
    scene, context = prepare_scene(scenario, seed, scene_phase or phase, index, world)
    if parameters is None:
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), PHASES[phase], int(index), 1]))
        parameters = training_parameters(scenario, context, rng, world)
    # The episode seed (executor noise) follows the scene, so the methods meet identical worlds.
    return Trial(
        scenario,
        phase,
        index,
        episode_seed(seed, scene_phase or phase, index),
        scene,
        context,
        parameters,
        None if snapshot is None else str(snapshot),
        world,
    )


def run_trial(trial: Trial) -> Episode:
    """Execute one trial in this process's physics client (worker entry point)."""
    action = get_scenario(trial.scenario).action
    return get_world(trial.world).execute_trial(action, trial.scene, trial.context, trial.parameters, trial.seed, trial.snapshot)
