"""Trajectory-shape buckets of Waymo's mAP, classified from the ground truth.

This follows ``ClassifyTrack`` in Waymo's motion_metrics_utils.cc. The start state is the *current*
state; the end state is the last valid future state. With ``delta`` the end position minus the start
position, ``(dx, dy)`` the same vector in the start heading frame (dx ahead, dy to the left) and
``dh`` the end heading minus the start heading:

1. STATIONARY if max(start speed, end speed) < 2.0 m/s and |delta| < 5.0 m;
2. else, if |dh| < pi/6: STRAIGHT if |dy| < 5.0 m, otherwise STRAIGHT_LEFT (dy > 0) or STRAIGHT_RIGHT;
3. else, if dh < -pi/6 and dy < 0: RIGHT_U_TURN if dx < -5.0 m, otherwise RIGHT_TURN;
4. else LEFT_U_TURN if dx < -5.0 m, otherwise LEFT_TURN.

A U-turn is told apart from a turn by the *longitudinal* displacement (the agent ends more than 5 m
behind where it started), not by a heading threshold such as 5pi/6: the published classifier has none.

One deliberate difference: Waymo takes ``dh`` as a raw difference of headings; here it is wrapped into
[-pi, pi) first, so a straight path whose heading crosses +-pi is not read as a turn. Paths turning by
more than 180 degrees (rare within 8 s) are the only ones this changes otherwise.
"""

from __future__ import annotations

import math
from enum import Enum
from typing import Final

import numpy as np

from densetnt_rt.metrics._validate import as_bool, as_float, same_shape

MAX_SPEED_FOR_STATIONARY_MPS: Final = 2.0
MAX_DISPLACEMENT_FOR_STATIONARY_M: Final = 5.0
MAX_LATERAL_DISPLACEMENT_FOR_STRAIGHT_M: Final = 5.0
MIN_LONGITUDINAL_DISPLACEMENT_FOR_U_TURN_M: Final = -5.0
MAX_ABS_HEADING_DIFF_FOR_STRAIGHT_RAD: Final = math.pi / 6.0


class TrajectoryType(str, Enum):
    """The eight shape buckets (Waymo's ``TrajectoryType``)."""

    STATIONARY = "stationary"
    STRAIGHT = "straight"
    STRAIGHT_LEFT = "straight_left"
    STRAIGHT_RIGHT = "straight_right"
    LEFT_U_TURN = "left_u_turn"
    LEFT_TURN = "left_turn"
    RIGHT_U_TURN = "right_u_turn"
    RIGHT_TURN = "right_turn"


def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """Angle(s) wrapped into [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def classify_trajectory(
    current_xy: np.ndarray,
    current_heading: float,
    current_speed_mps: float,
    gt: np.ndarray,
    gt_valid: np.ndarray,
    gt_heading: np.ndarray,
    gt_speed_mps: np.ndarray,
) -> TrajectoryType | None:
    """Shape bucket of a ground-truth future.

    Args:
        current_xy: (2,) float64 current position.
        current_heading: current heading, radians.
        current_speed_mps: current speed.
        gt: (T, 2) float64 future positions; gt_valid: (T,) bool.
        gt_heading: (T,) float64 future headings, radians.
        gt_speed_mps: (T,) float64 future speeds (only the last valid one is read).

    Returns:
        The bucket, or None when no future step is valid (Waymo then skips the sample).
    """
    g = as_float("gt", gt, 2, 2)
    t = g.shape[0]
    valid = as_bool("gt_valid", gt_valid, (t,))
    heading = same_shape("gt_heading", as_float("gt_heading", gt_heading, 1), (t,))
    speed = same_shape("gt_speed_mps", as_float("gt_speed_mps", gt_speed_mps, 1), (t,))
    if not valid.any():
        return None
    end = int(np.flatnonzero(valid)[-1])
    delta = g[end] - as_float("current_xy", current_xy, 1, 2)
    c, s = math.cos(current_heading), math.sin(current_heading)
    dx = float(delta[0] * c + delta[1] * s)
    dy = float(-delta[0] * s + delta[1] * c)
    dh = float(wrap_angle(heading[end] - current_heading))
    max_speed = max(float(current_speed_mps), float(speed[end]))
    return _bucket(float(np.hypot(*delta)), dx, dy, dh, max_speed)


def _bucket(displacement_m: float, dx: float, dy: float, dh: float, max_speed_mps: float) -> TrajectoryType:
    """The decision list of the module docstring."""
    if max_speed_mps < MAX_SPEED_FOR_STATIONARY_MPS and displacement_m < MAX_DISPLACEMENT_FOR_STATIONARY_M:
        return TrajectoryType.STATIONARY
    if abs(dh) < MAX_ABS_HEADING_DIFF_FOR_STRAIGHT_RAD:
        if abs(dy) < MAX_LATERAL_DISPLACEMENT_FOR_STRAIGHT_M:
            return TrajectoryType.STRAIGHT
        return TrajectoryType.STRAIGHT_RIGHT if dy < 0 else TrajectoryType.STRAIGHT_LEFT
    if dh < -MAX_ABS_HEADING_DIFF_FOR_STRAIGHT_RAD and dy < 0:
        if dx < MIN_LONGITUDINAL_DISPLACEMENT_FOR_U_TURN_M:
            return TrajectoryType.RIGHT_U_TURN
        return TrajectoryType.RIGHT_TURN
    if dx < MIN_LONGITUDINAL_DISPLACEMENT_FOR_U_TURN_M:
        return TrajectoryType.LEFT_U_TURN
    return TrajectoryType.LEFT_TURN
