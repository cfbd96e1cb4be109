"""Rotated-box overlap (separating axis theorem) and the overlap rate of the most likely mode."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from densetnt_rt.metrics import (
    AgentBoxes,
    TargetBox,
    boxes_overlap,
    has_overlap,
    most_likely_overlap,
    trajectory_headings,
)

T = 30
CAR = np.array([4.0, 2.0])


def overlap(center_b, heading_b, size_b=CAR, center_a=(0.0, 0.0), heading_a=0.0, size_a=CAR) -> bool:
    a, b = np.asarray(center_a), np.asarray(center_b)
    return bool(boxes_overlap(a, heading_a, size_a, b, heading_b, np.asarray(size_b)))


def test_axis_aligned_touching_is_not_overlap() -> None:
    assert overlap((3.9, 0.0), 0.0)
    assert not overlap((4.0, 0.0), 0.0)
    assert not overlap((4.1, 0.0), 0.0)
    assert overlap((0.0, 1.9), 0.0) and not overlap((0.0, 2.0), 0.0)


def test_rotated_boxes_separated_on_a_diagonal_axis() -> None:
    # a 2x2 square at 45 degrees: its bounding box overlaps the car's, the boxes do not (corner (2, 1) of the
    # car lies below the square's edge x + y = 3 + 1.9 - sqrt(2))
    square = np.array([2.0, 2.0])
    assert not overlap((3.0, 1.9), math.pi / 4, square)
    assert overlap((2.5, 1.5), math.pi / 4, square)  # |dx| + |dy| = 1 <= sqrt(2): the car's corner is inside


def test_rotation_of_a_long_box() -> None:
    # a car across the road (heading +y) reaches 2 m sideways, one along the road 1 m
    assert overlap((0.0, 2.9), math.pi / 2)
    assert not overlap((0.0, 3.1), math.pi / 2)
    assert not overlap((0.0, 2.1), 0.0)


def test_broadcast_over_agents_and_steps() -> None:
    centers = np.array([[[3.9, 0.0], [4.1, 0.0]], [[0.0, 0.0], [10.0, 10.0]]])  # (2, 2, 2)
    hit = boxes_overlap(np.zeros(2), 0.0, CAR, centers, np.zeros((2, 2)), np.broadcast_to(CAR, (2, 1, 2)))
    assert hit.tolist() == [[True, False], [True, False]]


def test_trajectory_headings() -> None:
    straight = np.stack([np.zeros(5), np.arange(1.0, 6)], axis=-1)
    np.testing.assert_allclose(trajectory_headings(straight, np.zeros(2), 0.0), np.full(5, math.pi / 2))
    still = np.zeros((5, 2))
    np.testing.assert_allclose(trajectory_headings(still, np.zeros(2), 0.3), np.full(5, 0.3))
    wait_then_go = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 0.0]])
    # step 1 already points into the first motion; the last step keeps the last direction
    np.testing.assert_allclose(trajectory_headings(wait_then_go, np.zeros(2), 1.0), [1.0, 0.0, 0.0, 0.0, 0.0])
    corner = np.array([[1.0, 0.0], [1.0, 1.0]])
    np.testing.assert_allclose(trajectory_headings(corner, np.zeros(2), 0.0), [math.pi / 4, math.pi / 2])
    across_pi = np.array([[-1.0, 0.01], [-2.0, -0.01]])  # heading near +-pi stays near +-pi
    assert abs(abs(trajectory_headings(across_pi, np.zeros(2), 0.0)[0]) - math.pi) < 0.02


def parked(xy, heading, n_steps: int = T, valid: bool = True) -> AgentBoxes:
    return AgentBoxes(
        xy=np.broadcast_to(np.asarray(xy, float), (1, n_steps, 2)).copy(),
        heading=np.full((1, n_steps), heading),
        length_m=np.array([4.0]),
        width_m=np.array([2.0]),
        valid=np.full((1, n_steps), valid),
    )


def drive_x(n_steps: int = T) -> np.ndarray:
    return np.stack([np.arange(1.0, n_steps + 1), np.zeros(n_steps)], axis=-1)


TARGET = TargetBox(4.0, 2.0, np.zeros(2), 0.0)


def test_has_overlap_with_rotated_parked_car() -> None:
    assert has_overlap(drive_x(), TARGET, parked((10.0, 2.2), math.pi / 2))  # reaches down to y = 0.2
    assert not has_overlap(drive_x(), TARGET, parked((10.0, 2.2), 0.0))  # reaches down to y = 1.2
    assert has_overlap(drive_x(), TARGET, parked((10.0, 0.0), math.pi / 2))
    assert not has_overlap(drive_x(), TARGET, parked((10.0, 3.1), 0.0))


def test_invalid_boxes_and_last_step() -> None:
    assert not has_overlap(drive_x(), TARGET, parked((10.0, 0.0), 0.0, valid=False))
    ahead = parked((20.0, 0.0), 0.0)  # touches it at step 15 (x = 16), overlaps from step 16
    assert has_overlap(drive_x(), TARGET, ahead)
    assert has_overlap(drive_x(), TARGET, ahead, last_step=16)
    assert not has_overlap(drive_x(), TARGET, ahead, last_step=15)
    with pytest.raises(ValueError, match=re.escape("others has 29 steps, the trajectory 30")):
        has_overlap(drive_x(), TARGET, parked((0.0, 0.0), 0.0, n_steps=T - 1))


def test_a_stationary_target_keeps_its_current_heading() -> None:
    still = np.zeros((T, 2))
    other = parked((0.0, 2.5), 0.0)  # spans y in [1.5, 3.5]
    assert has_overlap(still, TargetBox(4.0, 2.0, np.zeros(2), math.pi / 2), other)  # spans y in [-2, 2]
    assert not has_overlap(still, TargetBox(4.0, 2.0, np.zeros(2), 0.0), other)  # spans y in [-1, 1]


def test_only_the_most_likely_mode_counts() -> None:
    pred = np.stack([drive_x(), drive_x() + [0.0, 10.0]])
    other = parked((10.0, 0.0), 0.0)
    assert most_likely_overlap(pred, np.array([0.7, 0.3]), TARGET, other) == 1.0
    assert most_likely_overlap(pred, np.array([0.3, 0.7]), TARGET, other) == 0.0


def test_box_validation() -> None:
    with pytest.raises(ValueError, match="length_m"):
        TargetBox(0.0, 2.0, np.zeros(2), 0.0)
    with pytest.raises(ValueError, match="AgentBoxes.heading"):
        AgentBoxes(np.zeros((1, 3, 2)), np.zeros((1, 2)), np.ones(1), np.ones(1), np.ones((1, 3), bool))
