"""Shared cases for the simulation tests."""

from __future__ import annotations

import numpy as np

from execplain.sim.perception import estimate_handle
from execplain.sim.scenarios import scenario
from execplain.sim.scenes import HandleScene


def handle_case(kind: str, seed: int = 3) -> tuple[HandleScene, dict]:
    rng = np.random.default_rng(seed)
    scene = scenario(kind).sample_scene(rng)
    assert isinstance(scene, HandleScene)
    return scene, estimate_handle(scene, rng)


def offset_parameters(scene: HandleScene, context: dict, true_offset: tuple[float, float, float]) -> dict[str, float]:
    """Parameters (relative to the estimated box centre) that put the gripper at the true handle
    centre plus `true_offset` (along the bar = y for the drawer, z for the fridge)."""
    est = (np.asarray(context["handle_min"]) + np.asarray(context["handle_max"])) / 2
    target = np.asarray(scene.handle_center) + np.asarray(true_offset)
    return dict(zip(("dx", "dy", "dz"), (target - est).tolist()))
