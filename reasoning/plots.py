"""Pictures of an execution model: the training points as in the paper's Fig. 3 (gripper-handle
offsets) and Fig. 4 (object-goal x, y and pull time), green for successful and red for failed
executions (severe ones marked x), and F's success map with R's accepted region.

Matplotlib's object API (no pyplot): each figure owns its Agg canvas, so the experiment runner
writes files and the service renders PNG bytes with the same code.
"""

from __future__ import annotations

import io
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from execplain.rules.experiences import parse_context, parse_experiences
from execplain.rules.relations import environment, features, ground, ground_mode

from .severity import DEFAULT_MAX_SEVERE_RISK

__all__ = [
    "training_points",
    "training_points_figure",
    "success_map_figure",
    "severe_map_png",
    "figure_png",
    "save_figure",
    "training_points_png",
    "success_map_png",
    "SuccessMapUnavailable",
]

GREEN, RED = "#2ca02c", "#d62728"
GRID = 101  # success-map resolution per axis (one F prediction and one clingo verdict per cell)
_RENDER = threading.Lock()  # FreeType's font cache is shared between figures: draw one at a time


class SuccessMapUnavailable(ValueError):
    """The action has no two-parameter slice we know how to draw (neither a grasp nor a pull)."""


def _figure(width_in: float, height_in: float) -> Any:
    # deferred: matplotlib loads only when a plot is drawn
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    return fig


def training_points(spec: Any, experiences: Sequence[Mapping[str, Any]]) -> tuple[np.ndarray, tuple[str, ...]]:
    """The plotted coordinates (n x k, k <= 3) and axis labels, read from the spec: the action's
    parameter features (at most three), preceded by as many of its constraint features as leave
    three axes, in the spec's order. For the paper's actions this is Fig. 3 (the gripper offsets
    dx, dy, dz) and Fig. 4 (the object-goal x and y, then the pull time)."""

    batch = parse_experiences(spec, list(experiences))
    x = features(spec, environment(spec, batch.context, batch.parameters))
    units = {p.name: p.unit for p in spec.parameters}
    if spec.mixed:  # F's features mix parameters and context: plot the parameters themselves beside the constraints
        p = min(len(spec.parameters), 3)
        constraints = list(spec.constraint_dims)[: 3 - p]
        labels = [_label(spec.features[i].name, spec.features[i].unit) for i in constraints]
        labels += [_label(q.name, q.unit) for q in spec.parameters[:p]]
        return np.column_stack([x[:, constraints], batch.parameters[:, :p]]).reshape(-1, len(labels)), tuple(labels)
    parameters = [i for i, f in enumerate(spec.features) if not f.is_constraint][:3]
    constraints = [i for i, f in enumerate(spec.features) if f.is_constraint][: 3 - len(parameters)]
    columns = constraints + parameters
    labels = []
    for i in columns:
        f = spec.features[i]
        labels.append(_label(f.name, f.unit or units.get(f.parameter or "", "")))
    return x[:, columns].reshape(-1, len(columns)), tuple(labels)


def _label(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit else name


def training_points_figure(spec: Any, experiences: Sequence[Mapping[str, Any]], title: str) -> Any:
    """Fig. 3 / Fig. 4: the training experiences in parameter (and constraint) space."""
    pts, labels = training_points(spec, experiences)
    success = np.array([bool(e["success"]) for e in experiences], dtype=bool)
    severe = np.array([e.get("severity") == "severe" for e in experiences], dtype=bool)
    fig = _figure(5.5, 4.5)
    three = pts.shape[1] >= 3
    ax = fig.add_subplot(projection="3d") if three else fig.add_subplot()
    if pts.shape[1] == 1:
        pts = np.column_stack([pts[:, 0], np.zeros(len(pts))])
    for mask, color, marker, label in (
        (success, GREEN, "o", "success"),
        (~success & ~severe, RED, "o", "failure"),
        (severe, RED, "x", "severe failure"),
    ):
        if mask.any():
            extra = {"depthshade": False} if three else {}
            ax.scatter(*pts[mask].T[:3], c=color, marker=marker, s=18, label=label, **extra)
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title(title, fontsize=10)
    ax.tick_params(labelsize=7)
    for axis, label in zip(("x", "y", "z"), labels):
        if hasattr(ax, f"set_{axis}label"):
            getattr(ax, f"set_{axis}label")(label)
    fig.subplots_adjust(left=0.02, right=0.95, bottom=0.05, top=0.92)
    return fig


def _median_context(spec: Any, contexts: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    median = {
        f.name: np.median(np.asarray([np.atleast_1d(c[f.name]) for c in contexts], dtype=float), axis=0).tolist() for f in spec.context
    }
    return {k: (v[0] if len(v) == 1 else v) for k, v in median.items()}


def _panel_inputs(
    spec: Any, contexts: Sequence[Mapping[str, Any]], median: dict[str, Any], gx: np.ndarray, gy: np.ndarray, y_is_dz: bool
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Context arrays and parameters (n rows) for every grid cell of one panel."""
    n = gx.size
    if spec.name == "pull":
        goal = np.asarray(median["goal_position"], dtype=float)
        # the table edge is fixed, so the edge distance grows with the object's offset: fit it
        rel = np.asarray([c["object_position"][0] - c["goal_position"][0] for c in contexts])
        edge = np.asarray([float(np.atleast_1d(c["edge_distance"])[0]) for c in contexts])
        slope, intercept = np.polyfit(rel, edge, 1) if np.ptp(rel) > 0 else (0.0, float(edge.mean()))
        ctx = {
            "object_position": np.column_stack([goal[0] + gx.ravel(), np.full(n, goal[1]), np.full(n, goal[2])]),
            "goal_position": np.repeat(goal[None, :], n, axis=0),
            "edge_distance": intercept + slope * gx.ravel(),
        }
        return ctx, gy.reshape(-1, 1)
    ctx = {k: np.repeat(v, n, axis=0) for k, v in parse_context(spec, median).items()}
    params = np.zeros((n, 3))
    params[:, 0] = gx.ravel()
    params[:, 2 if y_is_dz else 1] = gy.ravel()
    return ctx, params


def _success_mean(success_model: Any, x: np.ndarray) -> np.ndarray:
    """F's mean at x, clipped to [0, 1] (the mean alone when the model offers it: no variance solve)."""
    if hasattr(success_model, "predict_mean"):
        return np.clip(success_model.predict_mean(x), 0.0, 1.0)
    return success_model.predict(x)[0]


def success_map_figure(model: Any, experiences: Sequence[Mapping[str, Any]], title: str, grid: int = GRID, severe: bool = False) -> Any:
    """F's predicted success over two feature dimensions, with R's accepted region (clingo's
    verdict on the same grid) outlined: grasps over (dx, dz) and (dx, dy) at the median context,
    pulls over (object-goal x, duration) on the goal's line. ``severe``: the severity model S's
    predicted severe risk on the same grid instead, with guided's bound outlined (dashed)."""

    spec = model.spec
    if severe and getattr(model, "severity_model", None) is None:
        raise SuccessMapUnavailable("the model has no severity model: none of its experiences failed severely")
    unit = np.linspace(-1.0, 1.0, grid)
    if spec.name == "pull":
        panels = [("object - goal x [m]", "duration [s]", np.linspace(0.0, 0.35, grid), np.linspace(0.0, 4.0, grid))]
    elif tuple(spec.parameter_names) == ("dx", "dy", "dz"):
        panels = [("dx [m]", "dz [m]", unit * 0.3, unit * 0.15), ("dx [m]", "dy [m]", unit * 0.3, unit * 0.25)]
    else:
        raise SuccessMapUnavailable(f"no success map for action {spec.name!r}: only grasps (dx, dy, dz) and pulls are drawn")
    contexts = [e["context"] for e in experiences]
    if not contexts:
        raise SuccessMapUnavailable("no training experiences to take the median context from")
    median = _median_context(spec, contexts)
    fig = _figure(5.2 * len(panels), 4.2)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (xl, yl, xs, ys) in zip(axes, panels):
        gx, gy = np.meshgrid(xs, ys)
        ctx, params = _panel_inputs(spec, contexts, median, gx, gy, yl.startswith("dz"))
        env = environment(spec, ctx, params)
        mean = _success_mean(model.severity_model if severe else model.success_model, features(spec, env))
        accepted = model.checker().check(ground(spec, env), ground_mode(spec, env)).accepted
        if severe and 0.0 < DEFAULT_MAX_SEVERE_RISK < mean.max():
            ax.contour(gx, gy, mean.reshape(gx.shape), levels=[DEFAULT_MAX_SEVERE_RISK], colors="k", linewidths=1.0, linestyles="dashed")
        im = ax.imshow(
            mean.reshape(gx.shape),
            cmap="Reds" if severe else "RdYlGn",
            vmin=0,
            vmax=1,
            origin="lower",
            aspect="auto",
            extent=(xs[0], xs[-1], ys[0], ys[-1]),
            interpolation="nearest",
        )
        ax.contour(gx, gy, accepted.reshape(gx.shape).astype(float), levels=[0.5], colors="k", linewidths=1.2)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
    fig.suptitle(
        title
        + (f" (black: R's accepted region; dashed: severe risk {DEFAULT_MAX_SEVERE_RISK:g})" if severe else " (black: R's accepted region)")
    )
    right = 1.0 - 0.22 / len(panels)
    fig.subplots_adjust(left=0.15 / len(panels), right=right, bottom=0.12, top=0.89, wspace=0.25)
    # one colour bar on an axes placed by hand: matplotlib's automatic placement costs more than the map
    fig.colorbar(
        im,
        cax=fig.add_axes((right + 0.03 / len(panels), 0.12, 0.03 / len(panels), 0.77)),
        label="S: predicted severe risk" if severe else "F: predicted success",
    )
    return fig


def save_figure(fig: Any, target: str | Path | BinaryIO, dpi: int = 100) -> None:
    """Write ``fig`` as PNG to a path or a binary file object."""
    with _RENDER:
        fig.savefig(target, dpi=dpi, format="png")


def figure_png(fig: Any, dpi: int = 100) -> bytes:
    buf = io.BytesIO()
    save_figure(fig, buf, dpi)
    return buf.getvalue()


def training_points_png(spec: Any, experiences: Sequence[Mapping[str, Any]], title: str, dpi: int = 100) -> bytes:
    """Fig. 3 / Fig. 4 of a model's training experiences as PNG bytes."""
    return figure_png(training_points_figure(spec, experiences, title), dpi)


def success_map_png(model: Any, experiences: Sequence[Mapping[str, Any]], title: str, dpi: int = 100) -> bytes:
    """F's success map with R's accepted region as PNG bytes."""
    return figure_png(success_map_figure(model, experiences, title), dpi)


def severe_map_png(model: Any, experiences: Sequence[Mapping[str, Any]], title: str, dpi: int = 100) -> bytes:
    """The severity model's risk map with R's accepted region and guided's bound as PNG bytes
    (SuccessMapUnavailable for a model without one)."""
    return figure_png(success_map_figure(model, experiences, title, severe=True), dpi)
