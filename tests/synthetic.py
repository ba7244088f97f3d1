"""An analytic teacher: experiences labelled by a known success region (no physics).

Used by tests and benchmarks to check that the learner recovers the paper's
precondition sets exactly. The regions reproduce the paper's learned models (Sec. IV): the
drawer and fridge handle grasps and both pulling modes. Seeded; pure numpy.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["grasp_experiences", "pull_experiences"]


def _box(rng: np.random.Generator, n: int, vertical: bool) -> tuple[np.ndarray, np.ndarray]:
    centre = np.column_stack([rng.uniform(0.6, 0.9, n), rng.uniform(-0.2, 0.2, n), rng.uniform(0.4, 1.0, n)])
    length, thick = rng.uniform(0.25, 0.35, n), rng.uniform(0.02, 0.03, n)
    half = np.column_stack([thick / 2, thick / 2 if vertical else length / 2, length / 2 if vertical else thick / 2])
    return centre - half, centre + half


def grasp_experiences(n: int, *, vertical: bool = False, seed: int = 0, success_rate: float = 0.5) -> list[dict[str, Any]]:
    """Grasp offsets around an estimated handle box; success iff inside the handle's grasp region.

    Success region (metres, relative to the box centre): x in [-0.20, -0.08] (in front, not
    centred); along the handle's length within +-0.12 (never beyond the bar's ends); across it
    within +-0.008 (centred, neither above nor below for a horizontal bar).
    """
    rng = np.random.default_rng(seed)
    lo, hi = _box(rng, n, vertical)
    good = rng.random(n) < success_rate
    along = 2 if vertical else 1
    across = 1 if vertical else 2
    d = np.empty((n, 3))
    d[:, 0] = np.where(good, rng.uniform(-0.20, -0.08, n), rng.uniform(-0.35, 0.25, n))
    d[:, along] = np.where(good, rng.uniform(-0.12, 0.12, n), rng.uniform(-0.3, 0.3, n))
    d[:, across] = np.where(good, rng.uniform(-0.008, 0.008, n), rng.uniform(-0.15, 0.15, n))
    success = (d[:, 0] >= -0.20) & (d[:, 0] <= -0.08) & (np.abs(d[:, along]) <= 0.12) & (np.abs(d[:, across]) <= 0.008)
    severe = ~success & (d[:, 0] > 0.03)
    obj = "fridge_handle" if vertical else "drawer_handle"
    return [
        {
            "action": "grasp_handle",
            "object": obj,
            "context": {"handle_min": lo[i].tolist(), "handle_max": hi[i].tolist()},
            "parameters": {"dx": float(d[i, 0]), "dy": float(d[i, 1]), "dz": float(d[i, 2])},
            "success": bool(success[i]),
            "severity": "none" if success[i] else ("severe" if severe[i] else "failure"),
            "source": "human",
            "seed": seed,
        }
        for i in range(n)
    ]


def pull_experiences(n: int, *, seed: int = 0, speed: float = 0.1) -> list[dict[str, Any]]:
    """Pulls of an object along x towards a goal; success iff the duration matches distance/speed.

    The object sits behind the goal along the pull line (same y and z, known as in the paper),
    30% of short-distance trials start at the goal. Success iff |t - d/speed| <= 0.3 s on the same side of t_tau = 1.5 s as d of d_tau = 0.15 m; the
    pull does not exceed the edge distance (then it is severe).
    """
    rng = np.random.default_rng(seed)
    goal = np.array([0.45, 0.0, 0.78])
    long_ = rng.random(n) < 0.5
    rx = np.where(long_, rng.uniform(0.16, 0.4, n), np.where(rng.random(n) < 0.3, 0.0, rng.uniform(0.01, 0.14, n)))
    edge = goal[0] - 0.08 + rx  # distance from the object to the table edge, the goal sits 8 cm from it
    t_opt = rx / speed
    t = np.clip(t_opt + rng.normal(0, 0.45, n), 0.05, None)
    t = np.where(rng.random(n) < 0.5, t_opt + rng.uniform(-0.25, 0.25, n).clip(-t_opt, None), t)
    t = np.maximum(t, 0.0)
    # the goal tolerates +-0.3 s of pulling, but never across the 1.5 s / 15 cm mode boundary
    success = (np.abs(t - t_opt) <= 0.3) & ((t < 1.5) == (rx < 0.15))
    severe = t * speed > edge
    out = []
    for i in range(n):
        obj = goal + np.array([rx[i], 0.0, 0.0])
        out.append(
            {
                "action": "pull",
                "object": "cup",
                "context": {"object_position": obj.tolist(), "goal_position": goal.tolist(), "edge_distance": float(edge[i])},
                "parameters": {"duration": float(t[i])},
                "success": bool(success[i]),
                "severity": "none" if success[i] else ("severe" if severe[i] else "failure"),
                "source": "human",
                "seed": seed,
            }
        )
    return out
