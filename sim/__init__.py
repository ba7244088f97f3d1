"""PyBullet simulation of the paper's experiments: the scenario registry, scenes, executors, the
automatic teacher and the experiment runner (Mitrevski et al., IROS 2020, Sec. IV).

The names below load with their module on first use, so ``import execplain.sim.scenarios`` (the CLI's
choices) does not load the learner; PyBullet starts only when an episode runs.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_EXPORTS = {
    "execplain.sim.executors": ("PULL_SPEED", "Episode", "GraspSettings", "PullSettings", "execute_grasp", "execute_pull"),
    "execplain.sim.experiment": ("METHODS", "MODEL_METHODS", "ExperimentResult", "format_table", "run_experiment"),
    "execplain.sim.perception": ("HandlePerception", "PullPerception", "estimate_handle", "estimate_pull"),
    "execplain.sim.protocol": ("Trial", "episode_seed", "make_trial", "prepare_scene", "run_trial", "training_parameters"),
    "execplain.sim.scenarios": ("SCENARIOS", "SCENARIO_NAMES", "WORLDS", "WORLD_NAMES", "Scenario", "World", "scenario", "world"),
    "execplain.sim.scenes": ("HandleScene", "PullScene"),
    "execplain.sim.settings": ("ExperimentSettings",),
    "execplain.sim.teacher": ("Label", "Teacher"),
    "execplain.sim.trials": ("run_trials",),
    "execplain.sim.world": ("connect", "reset_world"),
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
    "ExperimentSettings",
    "Label",
    "Teacher",
    "run_trials",
    "connect",
    "reset_world",
]

if TYPE_CHECKING:
    from execplain.sim.executors import PULL_SPEED, Episode, GraspSettings, PullSettings, execute_grasp, execute_pull
    from execplain.sim.experiment import METHODS, MODEL_METHODS, ExperimentResult, format_table, run_experiment
    from execplain.sim.perception import HandlePerception, PullPerception, estimate_handle, estimate_pull
    from execplain.sim.protocol import Trial, episode_seed, make_trial, prepare_scene, run_trial, training_parameters
    from execplain.sim.scenarios import SCENARIO_NAMES, SCENARIOS, WORLD_NAMES, WORLDS, Scenario, World, scenario, world
    from execplain.sim.scenes import HandleScene, PullScene
    from execplain.sim.settings import ExperimentSettings
    from execplain.sim.teacher import Label, Teacher
    from execplain.sim.trials import run_trials
    from execplain.sim.world import connect, reset_world


def __getattr__(name: str) -> Any:
    if name not in _MODULE_OF:
        raise AttributeError(f"module 'execplain.sim' has no attribute {name!r}")
    value = getattr(importlib.import_module(_MODULE_OF[name]), name)
    globals()[name] = value
    return value
