"""An RGB-D head camera: TinyRenderer depth + segmentation, back-projection, a noise model.

The camera renders with `getCameraImage` (DIRECT, TinyRenderer); a pixel's depth-buffer value
becomes a metric depth along the optical axis, and a pixel (u, v) with depth z back-projects
through the pinhole intrinsics (fx, fy, cx, cy) to the camera frame. The robot maps camera points
to the world with the extrinsics it *believes* (true extrinsics times a seeded calibration error),
so an estimate carries the depth noise, the calibration error and the pixels it could not see.
OpenGL convention in the camera frame: x right, y up, the camera looks along -z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

__all__ = [
    "NOISE_FREE",
    "CameraIntrinsics",
    "CameraPose",
    "DepthNoise",
    "Frame",
    "back_project",
    "calibration_error",
    "grazing_cosine",
    "render_frame",
    "segment_id",
]


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole camera with square pixels; `fov_deg` is the vertical field of view."""

    width: int = 320
    height: int = 240
    fov_deg: float = 45.0
    near: float = 0.1
    far: float = 3.0

    @property
    def fy(self) -> float:
        return self.height / (2.0 * np.tan(np.radians(self.fov_deg) / 2.0))

    @property
    def fx(self) -> float:
        return self.fy

    @property
    def cx(self) -> float:
        return self.width / 2.0

    @property
    def cy(self) -> float:
        return self.height / 2.0


@dataclass(frozen=True)
class CameraPose:
    """Where the camera is and what it looks at (world frame, metres)."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]

    def world_from_camera(self) -> np.ndarray:
        """4x4 transform from the camera frame (x right, y up, looking along -z) to the world."""
        eye, target = np.asarray(self.eye, float), np.asarray(self.target, float)
        back = eye - target
        back /= np.linalg.norm(back)
        right = np.cross(np.array([0.0, 0.0, 1.0]), back)
        right /= np.linalg.norm(right)
        up = np.cross(back, right)
        X = np.eye(4)
        X[:3, 0], X[:3, 1], X[:3, 2], X[:3, 3] = right, up, back, eye
        return X


@dataclass(frozen=True)
class DepthNoise:
    """Sensor noise (metres, radians): depth sigma = base + quadratic x z^2 (structured-light
    sensors), a per-scene extrinsic calibration error, and pixels lost at grazing angles (the
    surface turned more than `grazing_deg` from the viewing ray returns nothing)."""

    depth_base_m: float = 0.001
    depth_quadratic: float = 0.0025  # 1/m: 3.5 mm at 1 m
    calibration_rotation_rad: float = 0.005  # per axis, about 0.3 deg
    calibration_translation_m: float = 0.004  # per axis
    grazing_deg: float = 75.0

    def depth_sigma(self, z: np.ndarray | float) -> np.ndarray:
        """Standard deviation (m) of a depth reading at depth `z` (m)."""
        return self.depth_base_m + self.depth_quadratic * np.asarray(z, dtype=float) ** 2


NOISE_FREE = DepthNoise(0.0, 0.0, 0.0, 0.0, 90.0)


@dataclass(frozen=True)
class Frame:
    """One rendered view: metric depth (H, W) along the optical axis and the segmentation (body + (link + 1) << 24)."""

    depth: np.ndarray
    segmentation: np.ndarray
    intrinsics: CameraIntrinsics
    pose: CameraPose


def render_frame(client: int, pose: CameraPose, intrinsics: CameraIntrinsics = CameraIntrinsics()) -> Frame:
    """Render depth and the link-level segmentation mask with TinyRenderer."""
    k = intrinsics
    view = p.computeViewMatrix(list(pose.eye), list(pose.target), [0.0, 0.0, 1.0], physicsClientId=client)
    proj = p.computeProjectionMatrixFOV(k.fov_deg, k.width / k.height, k.near, k.far, physicsClientId=client)
    _, _, _, depth_buffer, seg = p.getCameraImage(
        k.width,
        k.height,
        view,
        proj,
        renderer=p.ER_TINY_RENDERER,
        flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
        physicsClientId=client,
    )
    d = np.asarray(depth_buffer, dtype=float).reshape(k.height, k.width)
    z = k.far * k.near / (k.far - (k.far - k.near) * d)  # the OpenGL depth buffer is not linear in depth
    return Frame(z, np.asarray(seg, dtype=np.int64).reshape(k.height, k.width), k, pose)


def segment_id(body: int, link: int) -> int:
    """The segmentation value of `link` of `body` (ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX)."""
    return int(body) + ((int(link) + 1) << 24)


def _camera_points(depth: np.ndarray, k: CameraIntrinsics) -> np.ndarray:
    """(H, W, 3) points in the camera frame from metric depth. TinyRenderer samples column u at
    u - cx and row v at (H - 1 - v) - cy (rows counted from the top, no half-pixel offset),
    measured on a box centred on the optical axis."""
    v, u = np.mgrid[0 : k.height, 0 : k.width].astype(float)
    x = (u - k.cx) / k.fx * depth
    y = (k.height - 1 - v - k.cy) / k.fy * depth
    return np.stack([x, y, -depth], axis=-1)


def grazing_cosine(points: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """|cos| of the angle between each masked pixel's viewing ray and its surface normal, from
    neighbouring pixels of the same mask (one-sided where the other side leaves it); 1 where the
    mask has no neighbour to judge by."""
    h, w = mask.shape
    cos = np.ones((h, w))

    def diff(axis: int) -> tuple[np.ndarray, np.ndarray]:
        fwd = np.roll(points, -1, axis=axis) - points
        bwd = points - np.roll(points, 1, axis=axis)
        fwd_ok = np.roll(mask, -1, axis=axis) & mask
        bwd_ok = np.roll(mask, 1, axis=axis) & mask
        if axis == 0:
            fwd_ok[-1, :] = False
            bwd_ok[0, :] = False
        else:
            fwd_ok[:, -1] = False
            bwd_ok[:, 0] = False
        d = np.where(fwd_ok[..., None], fwd, bwd)
        return d, fwd_ok | bwd_ok

    du, ok_u = diff(1)
    dv, ok_v = diff(0)
    n = np.cross(du, dv)
    norm = np.linalg.norm(n, axis=-1)
    ray = points / np.maximum(np.linalg.norm(points, axis=-1, keepdims=True), 1e-9)
    judged = ok_u & ok_v & (norm > 1e-12)
    c = np.abs(np.sum(n * ray, axis=-1)) / np.maximum(norm, 1e-12)
    cos[judged] = c[judged]
    return cos


def calibration_error(rng: np.random.Generator, noise: DepthNoise) -> np.ndarray:
    """A seeded 4x4 error transform (camera frame): small rotation, small translation."""
    from scipy.spatial.transform import Rotation  # deferred: needed only on this path

    E = np.eye(4)
    E[:3, :3] = Rotation.from_rotvec(rng.normal(0.0, noise.calibration_rotation_rad, 3)).as_matrix()
    E[:3, 3] = rng.normal(0.0, noise.calibration_translation_m, 3)
    return E


def back_project(
    frame: Frame,
    segment: int,
    noise: DepthNoise = NOISE_FREE,
    rng: np.random.Generator | None = None,
    camera_error: np.ndarray | None = None,
) -> np.ndarray:
    """World points (n, 3) of the pixels showing `segment`, as the robot computes them: depth
    noise on each pixel, grazing pixels dropped, mapped with the believed extrinsics
    (world_from_camera @ camera_error)."""
    mask = frame.segmentation == segment
    points = _camera_points(frame.depth, frame.intrinsics)
    cos = grazing_cosine(points, mask)
    keep = mask & (cos >= np.cos(np.radians(noise.grazing_deg)) - 1e-12)
    z = frame.depth[keep]
    if rng is not None and (noise.depth_base_m > 0 or noise.depth_quadratic > 0):
        z = z + rng.normal(0.0, 1.0, z.shape) * noise.depth_sigma(z)
    v, u = np.nonzero(keep)
    k = frame.intrinsics
    cam = np.stack([(u - k.cx) / k.fx * z, (k.height - 1 - v - k.cy) / k.fy * z, -z, np.ones_like(z)])
    world_from_camera = frame.pose.world_from_camera()
    if camera_error is not None:
        world_from_camera = world_from_camera @ camera_error
    return (world_from_camera @ cam)[:3].T
