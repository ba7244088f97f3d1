"""The head camera and the handle detector: a known box seen from a known camera."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from execplain.sim.panda.camera import (
    NOISE_FREE,
    CameraIntrinsics,
    CameraPose,
    DepthNoise,
    back_project,
    calibration_error,
    render_frame,
    segment_id,
)
from execplain.sim.panda.perception import estimate_box
from execplain.sim.world import connect

HALF = np.array([0.01, 0.15, 0.01])  # a 2 x 30 x 2 cm bar, like the drawer handle
CENTER = np.array([0.80, 0.0, 0.75])
CAMERA = CameraPose(eye=(0.0, 0.0, 0.75), target=(0.80, 0.0, 0.75))  # straight at its front face


@pytest.fixture(scope="module")
def box_world() -> tuple[int, int]:
    client = connect()
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=HALF.tolist(), physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=HALF.tolist(), physicsClientId=client)
    body = p.createMultiBody(0, col, vis, basePosition=CENTER.tolist(), physicsClientId=client)
    return client, body


def _pixel_footprint(intrinsics: CameraIntrinsics, distance: float) -> float:
    return distance / intrinsics.fx


def test_a_noise_free_camera_gives_the_visible_geometry_exactly(box_world: tuple[int, int]) -> None:
    client, body = box_world
    k = CameraIntrinsics()
    frame = render_frame(client, CAMERA, k)
    points = back_project(frame, segment_id(body, -1), NOISE_FREE)
    lo, hi = estimate_box(points)
    front = CENTER[0] - HALF[0]
    # face-on, only the front face is visible: a box of zero depth at the face
    assert lo[0] == pytest.approx(front, abs=2e-3) and hi[0] == pytest.approx(front, abs=2e-3)
    # across, the pixel centres cover the face up to half a pixel from each edge
    pixel = _pixel_footprint(k, front)
    for axis in (1, 2):
        assert CENTER[axis] - HALF[axis] <= lo[axis] + 1e-4 <= CENTER[axis] - HALF[axis] + pixel
        assert CENTER[axis] + HALF[axis] - pixel <= hi[axis] - 1e-4 <= CENTER[axis] + HALF[axis]


def test_a_face_seen_too_obliquely_returns_no_pixels(box_world: tuple[int, int]) -> None:
    client, body = box_world
    # from far to the side the front face is seen at ~80 deg from its normal: the sensor loses it
    side = CameraPose(eye=(0.70, 0.80, 0.75), target=(float(CENTER[0]), float(CENTER[1]), float(CENTER[2])))
    frame = render_frame(client, side)
    all_points = back_project(frame, segment_id(body, -1), NOISE_FREE)
    kept = back_project(frame, segment_id(body, -1), DepthNoise(depth_base_m=0.0, depth_quadratic=0.0))
    assert len(kept) < len(all_points)


def test_a_noisy_camera_estimates_the_box_within_the_noise_bounds(box_world: tuple[int, int]) -> None:
    client, body = box_world
    noise = DepthNoise()
    frame = render_frame(client, CAMERA)
    front = CENTER[0] - HALF[0]
    sigma = float(noise.depth_sigma(front))
    for seed in range(5):
        rng = np.random.default_rng(seed)
        error = calibration_error(rng, noise)
        lo, hi = estimate_box(back_project(frame, segment_id(body, -1), noise, rng, error))
        # calibration: rotation (5 sigma) times the range, plus translation (5 sigma, 3 axes)
        calib = 5 * noise.calibration_rotation_rad * np.sqrt(3) * front + 5 * noise.calibration_translation_m * np.sqrt(3)
        depth = 5 * sigma  # the extreme of a few hundred normal draws
        assert abs(lo[0] - front) <= calib + depth and abs(hi[0] - front) <= calib + depth
        for axis in (1, 2):
            pixel = _pixel_footprint(CameraIntrinsics(), front)
            assert abs(lo[axis] - (CENTER[axis] - HALF[axis])) <= calib + pixel + depth * 0.2
            assert abs(hi[axis] - (CENTER[axis] + HALF[axis])) <= calib + pixel + depth * 0.2


def test_the_calibration_error_is_seeded() -> None:
    a = calibration_error(np.random.default_rng(3), DepthNoise())
    b = calibration_error(np.random.default_rng(3), DepthNoise())
    assert np.array_equal(a, b)
    assert not np.allclose(a, np.eye(4))


def test_depth_noise_grows_with_distance() -> None:
    noise = DepthNoise()
    assert noise.depth_sigma(0.5) < noise.depth_sigma(1.0) < noise.depth_sigma(2.0)


def test_the_world_from_camera_transform_maps_the_eye_and_the_optical_axis() -> None:
    X = CAMERA.world_from_camera()
    assert np.allclose(X[:3, 3], CAMERA.eye)
    assert np.allclose(X[:3, :3] @ np.array([0.0, 0.0, -1.0]), [1.0, 0.0, 0.0])  # looks along -z
