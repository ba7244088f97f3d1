"""The panda world as the protocol sees it: prepare (scene -> what the robot perceived) and execute.

`prepare` turns a floating-world scene spec and the episode's generator into the panda world's
scene (base stop, calibration seed) and renders the head camera once: perception runs where the
trial is made (the parameters are chosen from its context), and its result travels with the trial
to the worker, which only executes. Observations are cached per process by scene, since the
protocol makes the same evaluation scene's trial once per method.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from execplain.sim.executors import Episode
from execplain.sim.panda.episodes import execute_panda
from execplain.sim.panda.perception import Observation, ObservedScene, observe
from execplain.sim.panda.world import PandaScene, panda_scene
from execplain.sim.scenes import SceneSpec

__all__ = ["execute", "observe_cached", "prepare"]


@lru_cache(maxsize=512)
def observe_cached(pscene: PandaScene) -> Observation:
    """observe() in this process's panda world, once per scene."""
    return observe(pscene)


def prepare(scene: SceneSpec, rng: np.random.Generator) -> tuple[ObservedScene, dict[str, Any]]:
    """The panda world's scene for `scene` (drawing its base stop from `rng`), and the context the camera gives."""
    pscene = panda_scene(scene, rng)
    observation = observe_cached(pscene)
    return ObservedScene(pscene, observation), dict(observation.context)


def execute(
    observed: ObservedScene, context: dict[str, Any], parameters: dict[str, float], seed: int, snapshot_path: str | Path | None = None
) -> Episode:
    """Execute in this process's panda world; `context` must be what `prepare` perceived."""
    if context != observed.observation.context:
        from execplain.rules.errors import InputError  # deferred: needed only on this path

        raise InputError("a panda-world trial's context must be the one its camera perceived", field="context")
    return execute_panda(observed, parameters, seed, snapshot_path)
