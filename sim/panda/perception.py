"""Perception in the panda world: the head camera's points of the handle, and the box a handle
detector fits to them; the pulled object's detected centre (where the hand grasps it).

The true box never enters the context: the context is the axis-aligned box of the back-projected
handle pixels. Where the camera sees little (the bar's far side, grazing faces), the box is
the *visible* geometry, shifted by the depth noise and the calibration error; `estimate_error_m`
(estimated minus true box centre) measures the result. The pull context keeps the paper's
manually measured offsets (footnote 12); only the grasp point comes from the camera.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from execplain.sim.panda.arm import PARK
from execplain.sim.panda.camera import (
    CameraIntrinsics,
    DepthNoise,
    back_project,
    calibration_error,
    render_frame,
    segment_id,
)
from execplain.sim.panda.world import PandaScene, PandaWorld
from execplain.sim.perception import estimate_pull
from execplain.sim.scenes import HandleScene, PullScene

__all__ = ["Observation", "ObservedScene", "estimate_box", "observe"]

MIN_POINTS = 3  # fewer handle pixels than this: the detector found no handle


@dataclass(frozen=True)
class Observation:
    """What the robot perceived in one scene: the learner's context and simulation-side truth."""

    context: dict[str, Any]
    estimate_error_m: tuple[float, float, float]  # estimated box centre minus the true bar (or object) centre
    points: int
    grasp_point: tuple[float, float, float] | None = None  # pull: the detected object centre
    object_top: float | None = None  # pull: the detected object's top (m), which the hand's palm must clear


def estimate_box(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The detector's box: the axis-aligned extent of the segment's points."""
    return points.min(axis=0), points.max(axis=0)


def observe(
    pscene: PandaScene,
    world: PandaWorld | None = None,
    noise: DepthNoise = DepthNoise(),
    intrinsics: CameraIntrinsics = CameraIntrinsics(),
) -> Observation:
    """Stage the scene (arm at home), render the head camera, detect the handle or the object."""
    world = PandaWorld.for_process() if world is None else world
    built = world.stage(pscene, q=PARK)  # the arm parked out of the camera's view
    frame = render_frame(world.client, pscene.camera_pose(), intrinsics)
    rng = np.random.default_rng(np.random.SeedSequence([pscene.calibration_seed, 1]))
    error = calibration_error(rng, noise)
    scene = pscene.scene
    if isinstance(scene, HandleScene):
        segment = segment_id(built.furniture, built.handle_link)  # type: ignore[union-attr]
        truth = np.asarray(scene.handle_center)  # the bar's centre: what a grasp aims at
    else:
        assert isinstance(scene, PullScene)
        segment = segment_id(built.cup, -1)  # type: ignore[union-attr]
        truth = np.asarray(scene.object_position)
    points = back_project(frame, segment, noise, rng, error)
    if len(points) < MIN_POINTS:
        # nothing seen: the detector reports a point-sized box where it looked (the learner gets what a robot would)
        lo = hi = np.asarray(pscene.camera_pose().target, dtype=float)
    else:
        lo, hi = estimate_box(points)
    center = (lo + hi) / 2
    err = tuple(round(float(v), 5) for v in center - truth)
    if isinstance(scene, HandleScene):
        context: dict[str, Any] = {"handle_min": [round(float(v), 5) for v in lo], "handle_max": [round(float(v), 5) for v in hi]}
        return Observation(context, err, len(points))  # type: ignore[arg-type]
    grasp = (float(center[0]), float(center[1]), float(center[2]))
    return Observation(estimate_pull(scene), err, len(points), grasp, float(hi[2]))  # type: ignore[arg-type]


@dataclass(frozen=True)
class ObservedScene:
    """What an episode of the panda world needs: the scene (hidden from the learner) and what the
    robot perceived in it before choosing parameters."""

    scene: PandaScene
    observation: Observation
