"""PNG snapshots of a scene with PyBullet's TinyRenderer (works in headless DIRECT mode)."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

__all__ = ["render", "write_png", "snapshot"]


def render(
    client: int,
    target: tuple[float, float, float],
    width: int = 320,
    height: int = 240,
    distance: float = 1.1,
    yaw: float = -60.0,
    pitch: float = -25.0,
) -> np.ndarray:
    """Return an RGB image (height, width, 3) uint8 looking at `target`."""
    import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

    view = p.computeViewMatrixFromYawPitchRoll(target, distance, yaw, pitch, 0.0, 2, physicsClientId=client)
    proj = p.computeProjectionMatrixFOV(60.0, width / height, 0.05, 5.0, physicsClientId=client)
    _, _, rgba, _, _ = p.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=client)
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]


def write_png(path: str | Path, image: np.ndarray) -> None:
    """Write an RGB uint8 image as PNG (zlib only, no imaging library needed)."""
    image = np.ascontiguousarray(image, dtype=np.uint8)
    h, w, _ = image.shape
    raw = b"".join(b"\x00" + image[row].tobytes() for row in range(h))

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_bytes(png)


def snapshot(client: int, path: str | Path, target: tuple[float, float, float]) -> None:
    """Render the scene around `target` and save it as a PNG."""
    write_png(path, render(client, target))
