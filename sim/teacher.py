"""The automatic teacher: labels an executed action success, failure or severe failure.

The paper's human teacher judged each execution (Algorithm 1, getTeacherFeedback); the
paper names the severe failures: grasping — the robot went too far and hit the furniture;
pulling — the object was pulled over the table edge (Sec. IV-A, IV-B).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Teacher", "Label"]


@dataclass(frozen=True)
class Label:
    success: bool
    severity: str  # "none" | "failure" | "severe"
    reason: str


@dataclass(frozen=True)
class Teacher:
    """Thresholds of the automatic teacher (SI units)."""

    severe_force_n: float = 25.0  # gripper-furniture contact force during the approach
    min_opening_fraction: float = 0.5  # handle must follow at least this share of the pull
    fall_drop_m: float = 0.03  # the cup is off the table when its centre is this far below

    def label_grasp(self, max_contact_force: float, handle_travel: float, pull_distance: float) -> Label:
        """Severe if the gripper hit the furniture hard; success if the handle moved with it."""
        if max_contact_force > self.severe_force_n:
            return Label(False, "severe", f"gripper hit the furniture with {max_contact_force:.1f} N")
        if handle_travel >= self.min_opening_fraction * pull_distance:
            return Label(True, "none", f"handle followed the gripper by {handle_travel:.3f} m")
        return Label(False, "failure", f"handle moved only {handle_travel:.3f} m")

    def label_pull(
        self,
        final_position: tuple[float, float, float],
        goal_xy: tuple[float, float],
        goal_half_size: float,
        edge_x: float,
        rest_height: float,
    ) -> Label:
        """Severe if the object left the table; success if it rests inside the goal square."""
        x, y, z = final_position
        if z < rest_height - self.fall_drop_m or x < edge_x:
            return Label(False, "severe", "the object left the table")
        if abs(x - goal_xy[0]) <= goal_half_size and abs(y - goal_xy[1]) <= goal_half_size:
            return Label(True, "none", "the object rests in the goal region")
        side = "short of" if x > goal_xy[0] else "past"
        return Label(False, "failure", f"the object stopped {side} the goal region")
