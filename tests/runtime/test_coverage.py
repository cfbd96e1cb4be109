"""Goal coverage, endpoint spread and RMS jerk (densetnt_rt.metrics) against hand-computed values."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from densetnt_rt.metrics import endpoint_spread_m, goal_coverage, nearest_candidate_distance_m, rms_jerk_mps3

CANDIDATES = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 3.0]])


def test_nearest_distance_and_coverage_at_1_and_2_m() -> None:
    # (0.6, 0.8) is 1.0 m from (0, 0): covered at 1 m (<=); (11.5, 0) is 1.5 m from (10, 0): 2 m only;
    # (10, 5.5) is 2.5 m from (10, 3): neither; (5, 0) is 5 m from both (0, 0) and (10, 0)
    points = np.array([[0.6, 0.8], [11.5, 0.0], [10.0, 5.5], [5.0, 0.0]])
    assert nearest_candidate_distance_m(CANDIDATES, points) == pytest.approx([1.0, 1.5, 2.5, 5.0])
    covered = goal_coverage(CANDIDATES, points)
    assert covered.shape == (4, 2)
    assert covered.tolist() == [[True, True], [False, True], [False, False], [False, False]]
    assert goal_coverage(CANDIDATES, points, radii_m=(5.0,))[:, 0].tolist() == [True, True, True, True]


def test_no_candidates_covers_nothing() -> None:
    points = np.array([[0.0, 0.0]])
    assert nearest_candidate_distance_m(np.zeros((0, 2)), points).tolist() == [math.inf]
    assert goal_coverage(np.zeros((0, 2)), points).tolist() == [[False, False]]


def test_bad_shapes_are_refused() -> None:
    with pytest.raises(
        ValueError, match=re.escape("candidates: expected a 2-d with last axis 2 array, got shape (3, 3)")
    ):
        goal_coverage(np.zeros((3, 3)), np.zeros((1, 2)))


def test_endpoint_spread_is_the_mean_pairwise_distance() -> None:
    # pairs of (0,0), (3,0), (0,4): 3, 4 and 5 m -> mean 4 m
    assert endpoint_spread_m(np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])) == pytest.approx(4.0)
    assert endpoint_spread_m(np.array([[7.0, 1.0]])) == 0.0


def test_rms_jerk_of_straight_and_cubic_motion() -> None:
    t = np.arange(10) * 0.1
    straight = np.stack([5.0 * t, np.zeros_like(t)], -1)  # constant velocity: no jerk
    assert rms_jerk_mps3(straight, 0.1) == pytest.approx(0.0, abs=1e-9)
    cubic = np.stack([np.zeros_like(t), t**3], -1)  # y = t^3: jerk 6 m/s^3 everywhere (exact for cubics)
    assert rms_jerk_mps3(cubic, 0.1) == pytest.approx(6.0)
    # a single 1 cm bump: third differences 0.01, -0.03, 0.03, -0.01 m, i.e. 10, -30, 30, -10 m/s^3 at 10 Hz
    bump = np.zeros((7, 2))
    bump[3, 0] = 0.01
    assert rms_jerk_mps3(bump, 0.1) == pytest.approx(math.sqrt((100 + 900 + 900 + 100) / 4))
    assert math.isnan(rms_jerk_mps3(np.zeros((3, 2)), 0.1))
