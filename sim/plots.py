"""Plots like the paper's Fig. 3 (gripper-handle offsets) and Fig. 4 (object-goal x, y and pull
time), green for successful and red for unsuccessful executions (severe ones marked x)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_grasp_offsets", "plot_pull_points", "plot_training"]

GREEN, RED = "#2ca02c", "#d62728"


def _axes3d(title: str):  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(5.5, 4.5))
    ax = fig.add_subplot(projection="3d")
    ax.set_title(title)
    return fig, ax


def _scatter(ax: Any, points: np.ndarray, success: np.ndarray, severe: np.ndarray) -> None:
    for mask, color, marker, label in (
        (success, GREEN, "o", "success"),
        (~success & ~severe, RED, "o", "failure"),
        (severe, RED, "x", "severe failure"),
    ):
        if mask.any():
            ax.scatter(*points[mask].T, c=color, marker=marker, s=18, label=label, depthshade=False)
    ax.legend(loc="upper left", fontsize=7)


def plot_grasp_offsets(experiences: Sequence[dict[str, Any]], path: str | Path, title: str) -> None:
    """Fig. 3: gripper offsets (dx, dy, dz) from the estimated handle centre, metres."""
    pts = np.array([[e["parameters"][k] for k in ("dx", "dy", "dz")] for e in experiences], dtype=float)
    success = np.array([e["success"] for e in experiences], dtype=bool)
    severe = np.array([e["severity"] == "severe" for e in experiences], dtype=bool)
    fig, ax = _axes3d(title)
    _scatter(ax, pts, success, severe)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)


def plot_pull_points(experiences: Sequence[dict[str, Any]], path: str | Path, title: str) -> None:
    """Fig. 4: object-goal relative x, y (m) and pull duration (s)."""
    rows = []
    for e in experiences:
        o, g = e["context"]["object_position"], e["context"]["goal_position"]
        rows.append([o[0] - g[0], o[1] - g[1], e["parameters"]["duration"]])
    pts = np.array(rows, dtype=float)
    success = np.array([e["success"] for e in experiences], dtype=bool)
    severe = np.array([e["severity"] == "severe" for e in experiences], dtype=bool)
    fig, ax = _axes3d(title)
    _scatter(ax, pts, success, severe)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)


def plot_training(scenario: str, experiences: Sequence[dict[str, Any]], path: str | Path) -> None:
    """The training-set plot for `scenario` (Fig. 3 for handles, Fig. 4 for pulling)."""
    if scenario == "pull_cup":
        plot_pull_points(experiences, path, "Object pulling: training experiences")
    else:
        name = "Drawer" if scenario == "drawer_handle" else "Fridge"
        plot_grasp_offsets(experiences, path, f"{name} handle: gripper offsets from the estimate")
