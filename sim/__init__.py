"""PyBullet simulation of the paper's experiments: the scenario registry, scenes, executors, the
automatic teacher and the experiment runner (Mitrevski et al., IROS 2020, Sec. IV).

The names below load with their module on first use, so ``import sim.scenarios`` (the CLI's
choices) does not load the learner; PyBullet starts only when an episode runs.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_EXPORTS = {
    "sim.executors": ("PULL_SPEED", "Episode", "GraspSettings", "PullSettings", "execute_grasp", "execute_pull"),
    "sim.experiment": ("METHODS", "MODEL_METHODS", "ExperimentResult", "format_table", "run_experiment"),
    "sim.perception": ("HandlePerception", "PullPerception", "estimate_handle", "estimate_pull"),
    "sim.protocol": ("Trial", "episode_seed", "make_trial", "prepare_scene", "run_trial", "training_parameters"),
    "sim.scenarios": ("SCENARIOS", "SCENARIO_NAMES", "WORLDS", "WORLD_NAMES", "Scenario", "World", "scenario", "world"),
    "sim.scenes": ("HandleScene", "PullScene"),
    "sim.teacher": ("Label", "Teacher"),
    "sim.trials": ("run_trials",),
    "sim.world": ("connect", "reset_world"),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = [
    "PULL_SPEED",
    "Episode",
    "GraspSettings",
    "PullSettings",
    "execute_grasp",
    "execute_pull",
    "METHODS",
    "MODEL_METHODS",
    "ExperimentResult",
    "format_table",
    "run_experiment",
    "HandlePerception",
    "PullPerception",
    "estimate_handle",
    "estimate_pull",
    "Trial",
    "episode_seed",
    "make_trial",
    "prepare_scene",
    "run_trial",
    "training_parameters",
    "SCENARIOS",
    "SCENARIO_NAMES",
    "WORLDS",
    "WORLD_NAMES",
    "Scenario",
    "World",
    "scenario",
    "world",
    "HandleScene",
    "PullScene",
    "Label",
    "Teacher",
    "run_trials",
    "connect",
    "reset_world",
]

if TYPE_CHECKING:
    from sim.executors import PULL_SPEED, Episode, GraspSettings, PullSettings, execute_grasp, execute_pull
    from sim.experiment import METHODS, MODEL_METHODS, ExperimentResult, format_table, run_experiment
    from sim.perception import HandlePerception, PullPerception, estimate_handle, estimate_pull
    from sim.protocol import Trial, episode_seed, make_trial, prepare_scene, run_trial, training_parameters
    from sim.scenarios import SCENARIO_NAMES, SCENARIOS, WORLD_NAMES, WORLDS, Scenario, World, scenario, world
    from sim.scenes import HandleScene, PullScene
    from sim.teacher import Label, Teacher
    from sim.trials import run_trials
    from sim.world import connect, reset_world


def __getattr__(name: str) -> Any:
    if name not in _MODULE_OF:
        raise AttributeError(f"module 'sim' has no attribute {name!r}")
    value = getattr(importlib.import_module(_MODULE_OF[name]), name)
    globals()[name] = value
    return value
