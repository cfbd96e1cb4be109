"""Waymo trajectory-shape buckets of crafted ground-truth paths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from densetnt_rt.metrics import TrajectoryType, classify_trajectory

T = 80


def path_to(end_xy: tuple[float, float], end_heading: float, speed: float = 10.0, start_heading: float = 0.0):
    """Linear positions from the origin to ``end_xy``; only the last valid state matters to the classifier."""
    frac = np.arange(1, T + 1)[:, None] / T
    gt = frac * np.asarray(end_xy, dtype=float)
    heading = start_heading + frac[:, 0] * (end_heading - start_heading)
    return classify_trajectory(np.zeros(2), start_heading, speed, gt, np.ones(T, bool), heading, np.full(T, speed))


@pytest.mark.parametrize(
    ("end_xy", "end_heading", "expected"),
    [
        ((80.0, 0.0), 0.0, TrajectoryType.STRAIGHT),
        ((80.0, 4.9), 0.2, TrajectoryType.STRAIGHT),
        ((60.0, 6.0), 0.0, TrajectoryType.STRAIGHT_LEFT),
        ((60.0, -6.0), 0.0, TrajectoryType.STRAIGHT_RIGHT),
        ((20.0, 20.0), math.pi / 2, TrajectoryType.LEFT_TURN),
        ((20.0, -20.0), -math.pi / 2, TrajectoryType.RIGHT_TURN),
        ((-6.0, 10.0), math.pi, TrajectoryType.LEFT_U_TURN),
        ((-6.0, -10.0), -math.pi, TrajectoryType.RIGHT_U_TURN),
        ((-4.0, -10.0), -math.pi, TrajectoryType.RIGHT_TURN),  # not 5 m behind the start
        ((-4.0, 10.0), math.pi, TrajectoryType.LEFT_TURN),
    ],
)
def test_buckets(end_xy, end_heading, expected) -> None:
    assert path_to(end_xy, end_heading) is expected


def test_right_u_turn_regardless_of_heading_sign() -> None:
    # end heading +pi and -pi are the same direction; the wrapped difference makes both a right U-turn
    assert path_to((-6.0, -10.0), math.pi) is TrajectoryType.RIGHT_U_TURN


def test_stationary_needs_both_low_speed_and_small_displacement() -> None:
    assert path_to((4.9, 0.0), 0.0, speed=1.9) is TrajectoryType.STATIONARY
    assert path_to((0.2, 0.1), 1.0, speed=0.0) is TrajectoryType.STATIONARY
    assert path_to((4.9, 0.0), 0.0, speed=2.1) is TrajectoryType.STRAIGHT
    assert path_to((5.1, 0.0), 0.0, speed=1.0) is TrajectoryType.STRAIGHT


def test_rotated_start_frame() -> None:
    # heading +y (the target frame): a left turn ends at -x, facing -x
    assert path_to((-20.0, 20.0), math.pi, start_heading=math.pi / 2) is TrajectoryType.LEFT_TURN
    assert path_to((20.0, 20.0), 0.0, start_heading=math.pi / 2) is TrajectoryType.RIGHT_TURN
    assert path_to((-6.0, 60.0), math.pi / 2, start_heading=math.pi / 2) is TrajectoryType.STRAIGHT_LEFT


def test_heading_wrap_is_straight() -> None:
    gt = np.stack([-np.arange(1.0, T + 1), np.zeros(T)], axis=-1)
    heading = np.full(T, -math.pi + 0.05)
    kind = classify_trajectory(np.zeros(2), math.pi - 0.05, 10.0, gt, np.ones(T, bool), heading, np.full(T, 10.0))
    assert kind is TrajectoryType.STRAIGHT


def test_uses_the_last_valid_state() -> None:
    gt = np.stack([np.arange(1.0, T + 1), np.zeros(T)], axis=-1)
    valid = np.ones(T, bool)
    valid[40:] = False
    gt[40:] = [[-50.0, 50.0]]  # garbage after the last valid state
    heading = np.zeros(T)
    heading[40:] = 3.0
    speed = np.full(T, 10.0)
    assert classify_trajectory(np.zeros(2), 0.0, 10.0, gt, valid, heading, speed) is TrajectoryType.STRAIGHT


def test_end_speed_is_read_at_the_last_valid_state() -> None:
    gt = np.stack([0.05 * np.arange(1.0, T + 1), np.zeros(T)], axis=-1)  # 2 m over the 40 valid steps
    valid = np.arange(T) < 40
    heading = np.zeros(T)
    speed = np.full(T, 0.5)
    speed[79] = 3.0  # invalid: ignored
    assert classify_trajectory(np.zeros(2), 0.0, 0.5, gt, valid, heading, speed) is TrajectoryType.STATIONARY
    speed[39] = 3.0
    assert classify_trajectory(np.zeros(2), 0.0, 0.5, gt, valid, heading, speed) is TrajectoryType.STRAIGHT


def test_no_valid_future_is_none() -> None:
    none_valid = np.zeros(T, bool)
    assert classify_trajectory(np.zeros(2), 0.0, 1.0, np.zeros((T, 2)), none_valid, np.zeros(T), np.zeros(T)) is None
