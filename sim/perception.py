"""Perception model: what the learner sees is an estimate, never the true scene.

On the HSR, successful grasps lay more than 10 cm in front of the estimated handle pose along x
(paper, Sec. IV-A: "inaccuracies in the handle depth estimate"). The handle estimate here is the
true box pushed away from the robot by a depth bias, inflated by the spread of a point-cloud
segment, and jittered. For pulling, the object-goal offset and the edge distance were measured
manually (footnote 12), so the context is exact; only the executor's grasp point is noisy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from execplain.sim.scenes import HandleScene, PullScene

__all__ = ["HandlePerception", "PullPerception", "estimate_handle", "estimate_pull", "grasp_point_estimate"]


@dataclass(frozen=True)
class HandlePerception:
    """Noise model of the handle detector (metres)."""

    depth_bias_low: float = 0.12
    depth_bias_high: float = 0.14
    inflation: float = 0.045
    center_noise: float = 0.003
    extent_noise: float = 0.002


@dataclass(frozen=True)
class PullPerception:
    """Noise of the object detector used for the grasp before pulling (metres)."""

    grasp_noise: float = 0.005


def estimate_handle(scene: HandleScene, rng: np.random.Generator, model: HandlePerception = HandlePerception()) -> dict[str, list[float]]:
    """Return the context {"handle_min", "handle_max"}: a biased, inflated, noisy box."""
    lo, hi = (np.asarray(v) for v in scene.handle_box())
    center = (lo + hi) / 2
    half = (hi - lo) / 2 + model.inflation + rng.normal(0.0, model.extent_noise, 3)
    center = center + rng.normal(0.0, model.center_noise, 3)
    center[0] += rng.uniform(model.depth_bias_low, model.depth_bias_high)
    half = np.maximum(half, 0.005)
    return {
        "handle_min": [round(float(v), 5) for v in center - half],
        "handle_max": [round(float(v), 5) for v in center + half],
    }


def estimate_pull(scene: PullScene) -> dict[str, object]:
    """Return the pull context: object and goal positions and the edge distance (known)."""
    return {
        "object_position": [round(float(v), 5) for v in scene.object_position],
        "goal_position": [round(float(v), 5) for v in scene.goal_position],
        "edge_distance": round(float(scene.edge_distance), 5),
    }


def grasp_point_estimate(
    scene: PullScene, rng: np.random.Generator, model: PullPerception = PullPerception()
) -> tuple[float, float, float]:
    """The detected object centre the executor grasps at (the midpoint of its point cloud)."""
    noise = rng.normal(0.0, model.grasp_noise, 2)
    x, y, z = scene.object_position
    return (float(x + noise[0]), float(y + noise[1]), float(z))
