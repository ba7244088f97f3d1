"""The learning-curve plot: ``guided`` successes against training episodes, random against active."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

__all__ = ["plot_learning_curves"]

COLOURS = {"random": "#7f7f7f", "active": "#1f77b4"}


def plot_learning_curves(
    curves: Mapping[str, Mapping[str, Sequence[Sequence[Mapping[str, int]]]]],
    path: str | Path,
    title: str = "guided successes after n training episodes",
) -> None:
    """One panel per scenario; per acquisition the median over seeds (line) and the range (band).

    ``curves[scenario][acquisition]`` is a list (one per seed) of learning-curve points
    ``{"episodes", "trials", "successes", ...}`` with the same episode counts."""
    import matplotlib  # deferred: needed only on this path

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # deferred: needed only on this path

    fig, axes = plt.subplots(1, len(curves), figsize=(4.2 * len(curves), 3.6), squeeze=False, sharey=True)
    for ax, (scenario, by_acq) in zip(axes[0], curves.items()):
        for acq, runs in by_acq.items():
            if not runs:
                continue
            x = np.asarray([p["episodes"] for p in runs[0]])
            y = np.asarray([[p["successes"] for p in run] for run in runs], dtype=float)
            trials = runs[0][0]["trials"]
            colour = COLOURS.get(acq)
            ax.plot(x, np.median(y, axis=0), marker="o", color=colour, label=f"{acq} (median of {len(runs)})")
            ax.fill_between(x, y.min(axis=0), y.max(axis=0), color=colour, alpha=0.2, linewidth=0)
        ax.set_title(scenario)
        ax.set_xlabel("training episodes (teacher-labelled)")
        ax.set_ylim(0, trials + 1)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(f"guided successes (of {trials} scenes)")
    axes[0][0].legend(loc="lower right", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
