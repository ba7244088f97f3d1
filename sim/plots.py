"""Plots like the paper's Fig. 3 (gripper-handle offsets) and Fig. 4 (object-goal x, y and pull
time), green for successful and red for unsuccessful executions (severe ones marked x)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_grasp_offsets", "plot_pull_points", "plot_training", "plot_success_map"]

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


def _plot_points(experiences: Sequence[dict[str, Any]], pts: np.ndarray, path: str | Path, title: str, labels: tuple[str, str, str]) -> None:
    success = np.array([e["success"] for e in experiences], dtype=bool)
    severe = np.array([e["severity"] == "severe" for e in experiences], dtype=bool)
    fig, ax = _axes3d(title)
    _scatter(ax, pts, success, severe)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_zlabel(labels[2])
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)


def plot_grasp_offsets(experiences: Sequence[dict[str, Any]], path: str | Path, title: str) -> None:
    """Fig. 3: gripper offsets (dx, dy, dz) from the estimated handle centre, metres."""
    pts = np.array([[e["parameters"][k] for k in ("dx", "dy", "dz")] for e in experiences], dtype=float)
    _plot_points(experiences, pts, path, title, ("x [m]", "y [m]", "z [m]"))


def plot_pull_points(experiences: Sequence[dict[str, Any]], path: str | Path, title: str) -> None:
    """Fig. 4: object-goal relative x, y (m) and pull duration (s)."""
    pts = np.array([[e["context"]["object_position"][0] - e["context"]["goal_position"][0],
                     e["context"]["object_position"][1] - e["context"]["goal_position"][1],
                     e["parameters"]["duration"]] for e in experiences], dtype=float)
    _plot_points(experiences, pts, path, title, ("x [m]", "y [m]", "t [s]"))


def plot_training(scenario: str, experiences: Sequence[dict[str, Any]], path: str | Path) -> None:
    """The training-set plot for `scenario` (Fig. 3 for handles, Fig. 4 for pulling)."""
    if scenario.startswith("pull_"):
        plot_pull_points(experiences, path, f"Object pulling ({scenario[5:]}): training experiences")
    else:
        name = scenario.removesuffix("_handle").replace("_", " ").capitalize()
        plot_grasp_offsets(experiences, path, f"{name} handle: gripper offsets from the estimate")


def plot_success_map(model: Any, experiences: Sequence[dict[str, Any]], path: str | Path, title: str) -> None:
    """F's predicted success over two feature dimensions, with R's accepted region (clingo's
    verdict on the same grid) outlined: grasps over (dx, dz) and (dx, dy) at the median context,
    pulls over (object-goal x, duration) on the goal's line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rules.experiences import parse_context
    from rules.relations import environment, features, ground, ground_mode

    spec = model.spec
    contexts = [e["context"] for e in experiences]
    median = {f.name: np.median(np.asarray([np.atleast_1d(c[f.name]) for c in contexts], dtype=float), axis=0).tolist()
              for f in spec.context}
    median = {k: (v[0] if len(v) == 1 else v) for k, v in median.items()}
    grid = np.linspace(-1.0, 1.0, 121)
    if spec.name == "pull":
        panels = [("object - goal x [m]", "duration [s]", np.linspace(0.0, 0.35, 121), np.linspace(0.0, 4.0, 121))]
    else:
        panels = [("dx [m]", "dz [m]", grid * 0.3, grid * 0.15), ("dx [m]", "dy [m]", grid * 0.3, grid * 0.25)]
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.2), squeeze=False)
    for ax, (xl, yl, xs, ys) in zip(axes[0], panels):
        gx, gy = np.meshgrid(xs, ys)
        n = gx.size
        if spec.name == "pull":
            goal = np.asarray(median["goal_position"], dtype=float)
            # the table edge is fixed, so the edge distance grows with the object's offset: fit it
            rel = np.asarray([c["object_position"][0] - c["goal_position"][0] for c in contexts])
            edge = np.asarray([float(np.atleast_1d(c["edge_distance"])[0]) for c in contexts])
            slope, intercept = np.polyfit(rel, edge, 1) if np.ptp(rel) > 0 else (0.0, float(edge.mean()))
            ctx = {"object_position": np.column_stack([goal[0] + gx.ravel(), np.full(n, goal[1]), np.full(n, goal[2])]),
                   "goal_position": np.repeat(goal[None, :], n, axis=0), "edge_distance": intercept + slope * gx.ravel()}
            params = gy.reshape(-1, 1)
        else:
            ctx = {k: np.repeat(v, n, axis=0) for k, v in parse_context(spec, median).items()}
            params = np.zeros((n, 3))
            params[:, 0] = gx.ravel()
            params[:, 2 if yl.startswith("dz") else 1] = gy.ravel()
        env = environment(spec, ctx, params)
        mean, _ = model.success_model.predict(features(spec, env))
        accepted = model.checker().check(ground(spec, env), ground_mode(spec, env)).accepted
        im = ax.pcolormesh(gx, gy, mean.reshape(gx.shape), cmap="RdYlGn", vmin=0, vmax=1, shading="auto")
        ax.contour(gx, gy, accepted.reshape(gx.shape).astype(float), levels=[0.5], colors="k", linewidths=1.2)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        fig.colorbar(im, ax=ax, label="F: predicted success")
    fig.suptitle(title + " (black: R's accepted region)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
