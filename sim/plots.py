"""The experiment runner's plots, written to files: Fig. 3 (gripper-handle offsets), Fig. 4
(object-goal x, y and pull time) and F's success map with R's region. The drawing itself is
``reasoning.plots``, shared with the service's PNG endpoints."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from reasoning.plots import save_figure, success_map_figure, training_points_figure

__all__ = ["plot_grasp_offsets", "plot_pull_points", "plot_training", "plot_success_map"]


def plot_grasp_offsets(experiences: Sequence[dict[str, Any]], path: str | Path, title: str) -> None:
    """Fig. 3: gripper offsets (dx, dy, dz) from the estimated handle centre, metres."""
    from rules.spec import load_action

    save_figure(training_points_figure(load_action("grasp_handle"), experiences, title), path, dpi=110)


def plot_pull_points(experiences: Sequence[dict[str, Any]], path: str | Path, title: str) -> None:
    """Fig. 4: object-goal relative x, y (m) and pull duration (s)."""
    from rules.spec import load_action

    save_figure(training_points_figure(load_action("pull"), experiences, title), path, dpi=110)


def plot_training(scenario: str, experiences: Sequence[dict[str, Any]], path: str | Path) -> None:
    """The training-set plot for `scenario` (Fig. 3 for handles, Fig. 4 for pulling)."""
    if scenario.startswith("pull_"):
        plot_pull_points(experiences, path, f"Object pulling ({scenario[5:]}): training experiences")
    else:
        name = scenario.removesuffix("_handle").replace("_", " ").capitalize()
        plot_grasp_offsets(experiences, path, f"{name} handle: gripper offsets from the estimate")


def plot_success_map(model: Any, experiences: Sequence[dict[str, Any]], path: str | Path, title: str) -> None:
    """F's predicted success with R's accepted region outlined (see reasoning.plots.success_map_figure)."""
    save_figure(success_map_figure(model, experiences, title), path, dpi=100)
