"""URDF text written at run time, saved under names derived from a hash of the content.

pybullet_data has no articulated drawer or door, so the cabinet, the fridge and the gripper are
written here. PyBullet caches files by path: re-writing a URDF at the same path would load the
old geometry, so every file is named by the SHA-1 of its text.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "Box",
    "HandleGeometry",
    "GripperGeometry",
    "cabinet_urdf",
    "fridge_urdf",
    "oven_urdf",
    "gripper_urdf",
    "write_urdf",
]


@dataclass(frozen=True)
class Box:
    """An axis-aligned box: centre and full size in metres (in its link frame)."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]


@dataclass(frozen=True)
class HandleGeometry:
    """A bar handle with two mounting posts; all sizes in metres.

    The bar is `length` long along its axis (y for the horizontal drawer handle, z for the
    vertical fridge handle) and `thickness` across; it stands `standoff` in front of the
    furniture front, held by posts `post` thick.
    """

    length: float = 0.30
    thickness: float = 0.02
    standoff: float = 0.06
    post: float = 0.015

    @property
    def front_x(self) -> float:
        """x of the furniture front relative to the bar centre."""
        return self.thickness / 2 + self.standoff


@dataclass(frozen=True)
class GripperGeometry:
    """A two-finger parallel gripper; its frame sits between the fingers at mid-length.

    Fingers point along local +x and close along local z.
    """

    finger_length: float = 0.09
    finger_thickness: float = 0.012
    finger_width: float = 0.025
    max_half_gap: float = 0.07
    palm_depth: float = 0.03
    palm_width: float = 0.07


def _box_xml(box: Box) -> str:
    c, s = box.center, box.size
    return f'<origin xyz="{c[0]:.5f} {c[1]:.5f} {c[2]:.5f}"/><geometry><box size="{s[0]:.5f} {s[1]:.5f} {s[2]:.5f}"/></geometry>'


def _link(name: str, boxes: list[Box], mass: float, rgba: str) -> str:
    parts = [f'<link name="{name}">']
    parts.append(
        f'<inertial><origin xyz="0 0 0"/><mass value="{mass:.4f}"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>'
    )
    for box in boxes:
        parts.append(f'<visual>{_box_xml(box)}<material name="{name}_m"><color rgba="{rgba}"/></material></visual>')
        parts.append(f"<collision>{_box_xml(box)}</collision>")
    parts.append("</link>")
    return "".join(parts)


def _handle_boxes(h: HandleGeometry, vertical: bool) -> list[Box]:
    """Bar plus posts, bar centre at the origin, posts reaching back to the front at front_x."""
    t, L = h.thickness, h.length
    post_len = h.standoff
    post_x = t / 2 + post_len / 2
    along = L / 2 - h.post / 2
    if vertical:
        bar = Box((0.0, 0.0, 0.0), (t, t, L))
        posts = [Box((post_x, 0.0, s * along), (post_len, h.post, h.post)) for s in (-1, 1)]
    else:
        bar = Box((0.0, 0.0, 0.0), (t, L, t))
        posts = [Box((post_x, s * along, 0.0), (post_len, h.post, h.post)) for s in (-1, 1)]
    return [bar, *posts]


def cabinet_urdf(handle: HandleGeometry) -> str:
    """A cabinet with one drawer on a prismatic joint (x, opening towards the robot) and a
    horizontal bar handle. The model origin is the bar centre with the drawer closed.

    Links: 0 = drawer (front panel), 1 = handle. The base is the carcass.
    """
    fx = handle.front_x
    panel = Box((fx + 0.01, 0.0, 0.0), (0.02, 0.50, 0.20))
    drawer_box = Box((fx + 0.22, 0.0, -0.02), (0.38, 0.46, 0.14))
    carcass = Box((fx + 0.02 + 0.25, 0.0, -0.225), (0.50, 0.54, 0.75))
    return (
        '<?xml version="1.0"?><robot name="cabinet">'
        + _link("carcass", [carcass], 0.0, "0.55 0.4 0.25 1")
        + _link("drawer", [panel, drawer_box], 2.0, "0.7 0.55 0.35 1")
        + _link("handle", _handle_boxes(handle, vertical=False), 0.2, "0.8 0.8 0.8 1")
        + '<joint name="drawer_slide" type="prismatic"><parent link="carcass"/><child link="drawer"/>'
        '<origin xyz="0 0 0"/><axis xyz="1 0 0"/><limit lower="-0.35" upper="0" effort="200" velocity="2"/></joint>'
        '<joint name="handle_fix" type="fixed"><parent link="drawer"/><child link="handle"/>'
        '<origin xyz="0 0 0"/></joint>'
        "</robot>"
    )


FRIDGE_DOOR_WIDTH = 0.55
FRIDGE_HANDLE_EDGE = 0.06  # handle axis to the free edge of the door


def fridge_urdf(handle: HandleGeometry) -> str:
    """A fridge whose door turns on a revolute joint (z axis at the far-left back corner) with a
    vertical bar handle near the free edge. The model origin is the bar centre with the door shut.

    Links: 0 = door, 1 = handle. Positive joint angles open the door towards the robot.
    """
    fx = handle.front_x
    thick = 0.03
    hinge = (fx + thick, -(FRIDGE_DOOR_WIDTH - FRIDGE_HANDLE_EDGE), 0.0)
    # Door geometry in the hinge frame.
    panel = Box((-thick / 2, FRIDGE_DOOR_WIDTH / 2, -0.05), (thick, FRIDGE_DOOR_WIDTH, 0.90))
    body = Box((fx + thick + 0.30, -(FRIDGE_DOOR_WIDTH / 2 - FRIDGE_HANDLE_EDGE), -0.35), (0.60, FRIDGE_DOOR_WIDTH, 1.60))
    return (
        '<?xml version="1.0"?><robot name="fridge">'
        + _link("body", [body], 0.0, "0.9 0.9 0.92 1")
        + _link("door", [panel], 3.0, "0.85 0.87 0.9 1")
        + _link("handle", _handle_boxes(handle, vertical=True), 0.2, "0.5 0.5 0.5 1")
        + _door_joints(hinge, "0 0 1", 1.6)
    )


def _door_joints(hinge: tuple[float, float, float], axis: str, upper: float) -> str:
    """A door on a revolute hinge at ``hinge`` (body frame) about ``axis``, opening to ``upper``
    rad, and the handle fixed to it where the shut door puts it (the model origin)."""
    return (
        '<joint name="door_hinge" type="revolute"><parent link="body"/><child link="door"/>'
        f'<origin xyz="{hinge[0]:.5f} {hinge[1]:.5f} {hinge[2]:.5f}"/><axis xyz="{axis}"/>'
        f'<limit lower="0" upper="{upper}" effort="200" velocity="2"/></joint>'
        '<joint name="handle_fix" type="fixed"><parent link="door"/><child link="handle"/>'
        f'<origin xyz="{-hinge[0]:.5f} {-hinge[1]:.5f} {-hinge[2]:.5f}"/></joint>'
        "</robot>"
    )


OVEN_DOOR_HEIGHT = 0.45
OVEN_HANDLE_TOP = 0.06  # handle axis below the top edge of the door


def oven_urdf(handle: HandleGeometry) -> str:
    """An oven whose door turns on a revolute joint along its bottom edge (y axis) with a
    horizontal bar handle near its top. The model origin is the bar centre with the door shut.

    Links: 0 = door, 1 = handle. Positive joint angles tip the door's top towards the robot.
    """
    fx = handle.front_x
    thick = 0.03
    drop = OVEN_DOOR_HEIGHT - OVEN_HANDLE_TOP
    hinge = (fx + thick, 0.0, -drop)
    panel = Box((-thick / 2, 0.0, OVEN_DOOR_HEIGHT / 2), (thick, 0.60, OVEN_DOOR_HEIGHT))  # in the hinge frame
    body = Box((fx + thick + 0.28, 0.0, -drop + 0.20), (0.56, 0.62, 0.80))
    return (
        '<?xml version="1.0"?><robot name="oven">'
        + _link("body", [body], 0.0, "0.25 0.25 0.27 1")
        + _link("door", [panel], 3.0, "0.15 0.15 0.17 1")
        + _link("handle", _handle_boxes(handle, vertical=False), 0.2, "0.75 0.75 0.75 1")
        + _door_joints(hinge, "0 -1 0", 1.5)
    )


def gripper_urdf(g: GripperGeometry) -> str:
    """A floating two-finger gripper: palm base link, two prismatic fingers (links 0 and 1).

    A finger joint's position is the half gap: the inner finger faces sit at z = +q and z = -q.
    """
    L, t, w = g.finger_length, g.finger_thickness, g.finger_width
    palm_h = 2 * (g.max_half_gap + t) + 0.01
    palm = Box((-(L / 2 + g.palm_depth / 2), 0.0, 0.0), (g.palm_depth, g.palm_width, palm_h))
    upper = Box((0.0, 0.0, t / 2), (L, w, t))
    lower = Box((0.0, 0.0, -t / 2), (L, w, t))
    joints = ""
    for name, axis in (("finger_upper", "0 0 1"), ("finger_lower", "0 0 -1")):
        joints += (
            f'<joint name="{name}_joint" type="prismatic"><parent link="palm"/><child link="{name}"/>'
            f'<origin xyz="0 0 0"/><axis xyz="{axis}"/>'
            f'<limit lower="0" upper="{g.max_half_gap:.4f}" effort="100" velocity="1"/></joint>'
        )
    return (
        '<?xml version="1.0"?><robot name="gripper">'
        + _link("palm", [palm], 0.4, "0.2 0.2 0.25 1")
        + _link("finger_upper", [upper], 0.05, "0.3 0.3 0.35 1")
        + _link("finger_lower", [lower], 0.05, "0.3 0.3 0.35 1")
        + joints
        + "</robot>"
    )


def _cache_dir() -> Path:
    root = os.environ.get("EXECPLAIN_URDF_DIR") or os.path.join(tempfile.gettempdir(), "execplain-urdf")
    path = Path(root)
    path.mkdir(parents=True, exist_ok=True)
    return path


def write_urdf(text: str, stem: str) -> str:
    """Write `text` to `<cache>/<stem>-<sha1>.urdf` unless it is there; return the path."""
    digest = hashlib.sha1(text.encode("utf-8")).hexdigest()[:16]
    path = _cache_dir() / f"{stem}-{digest}.urdf"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)  # atomic: parallel workers may write the same file
    return str(path)
