"""PyBullet simulation of the paper's experiments: scenes, executors, the automatic teacher and
the experiment runner (Mitrevski et al., IROS 2020, Sec. IV; issue 4).

PyBullet is imported lazily: importing this package does not start a physics client.
"""

from sim.executors import PULL_SPEED, Episode, GraspSettings, PullSettings, execute_grasp, execute_pull
from sim.experiment import METHODS, MODEL_METHODS, ExperimentResult, format_table, run_experiment, run_trials
from sim.perception import HandlePerception, PullPerception, estimate_handle, estimate_pull
from sim.protocol import Trial, episode_seed, make_trial, prepare_scene, run_trial, training_parameters
from sim.scenes import SCENARIOS, HandleScene, PullScene, sample_scene
from sim.teacher import Label, Teacher
from sim.world import connect, reset_world

__all__ = [
    "PULL_SPEED",
    "Episode",
    "GraspSettings",
    "PullSettings",
    "execute_grasp",
    "execute_pull",
    "MODEL_METHODS",
    "METHODS",
    "ExperimentResult",
    "format_table",
    "run_experiment",
    "run_trials",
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
    "HandleScene",
    "PullScene",
    "sample_scene",
    "Label",
    "Teacher",
    "connect",
    "reset_world",
]
