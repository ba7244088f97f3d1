"""The experiment runner's plots, written to files: Fig. 3 (gripper-handle offsets), Fig. 4
(object-goal x, y and pull time) and F's success map with R's region. The drawing itself is
``reasoning.plots``, shared with the service's PNG endpoints."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from execplain.reasoning.plots import save_figure, success_map_figure, training_points_figure
from execplain.rules.spec import load_action
from execplain.sim.scenarios import scenario as get_scenario

__all__ = ["plot_training", "plot_success_map"]


def plot_training(scenario: str, experiences: Sequence[dict[str, Any]], path: str | Path) -> None:
    """The training-set plot for `scenario` (Fig. 3 for handles, Fig. 4 for pulling), titled by the registry."""
    entry = get_scenario(scenario)
    save_figure(training_points_figure(load_action(entry.action), experiences, entry.plots.title), path, dpi=110)


def plot_success_map(model: Any, experiences: Sequence[dict[str, Any]], path: str | Path, title: str) -> None:
    """F's predicted success with R's accepted region outlined (see reasoning.plots.success_map_figure)."""
    save_figure(success_map_figure(model, experiences, title), path, dpi=100)
