"""Waymo miss criterion: heading frame, thresholds per horizon, speed scaling, invalid steps."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from densetnt_rt.metrics import (
    WAYMO_MISS_THRESHOLDS,
    MissThreshold,
    batch_mode_matches,
    horizon_step,
    lateral_longitudinal,
    mode_matches,
    speed_scale,
    waymo_miss,
)

T = 80
AT_3S, AT_5S, AT_8S = WAYMO_MISS_THRESHOLDS
FAST = 12.0  # scale 1.0


def case(offsets: list[tuple[float, float]], heading: float = 0.0):
    """Straight gt at 10 m/s along ``heading``; one mode per offset (world frame) at every step."""
    direction = np.array([math.cos(heading), math.sin(heading)])
    gt = np.arange(1.0, T + 1)[:, None] * direction
    pred = np.stack([gt + np.asarray(o) for o in offsets])
    return pred, gt, np.ones(T, bool), np.full(T, heading)


def test_horizon_steps_at_10hz() -> None:
    assert [horizon_step(th.horizon_s) for th in WAYMO_MISS_THRESHOLDS] == [29, 49, 79]
    thresholds = [(th.lateral_m, th.longitudinal_m) for th in WAYMO_MISS_THRESHOLDS]
    assert thresholds == [(1.0, 2.0), (1.8, 3.6), (3.0, 6.0)]
    assert horizon_step(3.0, dt_s=0.5) == 5


@pytest.mark.parametrize(
    ("speed", "scale"), [(0.0, 0.5), (1.4, 0.5), (6.2, 0.75), (11.0, 1.0), (25.0, 1.0), (3.8, 0.625)]
)
def test_speed_scale(speed: float, scale: float) -> None:
    assert speed_scale(speed) == pytest.approx(scale)


def test_lateral_longitudinal_in_rotated_frame() -> None:
    lat, lon = lateral_longitudinal(np.array([[1.0, 0.0]]), np.zeros(2), math.pi / 2)
    assert (lat[0], lon[0]) == pytest.approx((-1.0, 0.0))  # +x is to the right of a +y heading
    lat, lon = lateral_longitudinal(np.array([[1.0, 1.0]]), np.zeros(2), math.pi / 4)
    assert (lat[0], lon[0]) == pytest.approx((0.0, math.sqrt(2.0)))


def test_within_longitudinal_outside_lateral_is_a_miss() -> None:
    pred, gt, valid, heading = case([(1.5, 1.2)])
    assert waymo_miss(pred, gt, valid, heading, FAST, AT_3S) == 1.0
    pred, gt, valid, heading = case([(1.5, 1.2), (1.9, -0.9)])
    assert mode_matches(pred, gt, valid, heading, FAST, AT_3S).tolist() == [False, True]
    assert waymo_miss(pred, gt, valid, heading, FAST, AT_3S) == 0.0


def test_threshold_is_inclusive() -> None:
    pred, gt, valid, heading = case([(2.0, 1.0)])
    assert waymo_miss(pred, gt, valid, heading, FAST, AT_3S) == 0.0
    pred, gt, valid, heading = case([(2.0, 1.01)])
    assert waymo_miss(pred, gt, valid, heading, FAST, AT_3S) == 1.0


def test_rotated_gt_heading_frame() -> None:
    # heading +y: a world +x offset of 1.5 m is lateral (miss), a world +y offset of 1.9 m longitudinal (hit)
    pred, gt, valid, heading = case([(1.5, 0.0)], heading=math.pi / 2)
    assert waymo_miss(pred, gt, valid, heading, FAST, AT_3S) == 1.0
    pred, gt, valid, heading = case([(0.0, 1.9)], heading=math.pi / 2)
    assert waymo_miss(pred, gt, valid, heading, FAST, AT_3S) == 0.0
    # the same offsets under heading 0 swap roles
    pred, gt, valid, heading = case([(1.5, 0.0)])
    assert waymo_miss(pred, gt, valid, heading, FAST, AT_3S) == 0.0


def test_heading_is_read_at_the_measured_step() -> None:
    pred, gt, valid, heading = case([(1.5, 0.0)])
    heading = heading.copy()
    heading[29] = math.pi / 2  # only step 29 matters at 3 s
    assert waymo_miss(pred, gt, valid, heading, FAST, AT_3S) == 1.0


@pytest.mark.parametrize(
    ("speed", "lateral", "missed"),
    [(0.0, 0.45, 0.0), (0.0, 0.55, 1.0), (6.2, 0.7, 0.0), (6.2, 0.8, 1.0), (11.0, 0.95, 0.0)],
)
def test_speed_scaling_of_thresholds(speed: float, lateral: float, missed: float) -> None:
    pred, gt, valid, heading = case([(0.0, lateral)])
    assert waymo_miss(pred, gt, valid, heading, speed, AT_3S) == missed


def test_longer_horizons() -> None:
    pred, gt, valid, heading = case([(0.0, 1.7), (5.9, 0.0)])
    assert mode_matches(pred, gt, valid, heading, FAST, AT_5S).tolist() == [True, False]
    assert mode_matches(pred, gt, valid, heading, FAST, AT_8S).tolist() == [True, True]
    pred, gt, valid, heading = case([(0.0, 3.1)])
    assert waymo_miss(pred, gt, valid, heading, FAST, AT_8S) == 1.0


def test_invalid_measured_step_is_not_counted() -> None:
    pred, gt, valid, heading = case([(0.0, 0.0)])
    valid = valid.copy()
    valid[29] = False
    assert mode_matches(pred, gt, valid, heading, FAST, AT_3S) is None
    assert math.isnan(waymo_miss(pred, gt, valid, heading, FAST, AT_3S))
    assert waymo_miss(pred, gt, valid, heading, FAST, AT_5S) == 0.0  # other horizons unaffected


def test_batch_counted_mask() -> None:
    pred, gt, valid, heading = case([(0.0, 0.0), (0.0, 5.0)])
    valid2 = valid.copy()
    valid2[29] = False
    matches, counted = batch_mode_matches(
        np.stack([pred, pred]),
        np.stack([gt, gt]),
        np.stack([valid, valid2]),
        np.stack([heading, heading]),
        np.array([FAST, FAST]),
        AT_3S,
    )
    assert counted.tolist() == [True, False]
    assert matches.tolist() == [[True, False], [False, False]]


def test_bad_inputs() -> None:
    with pytest.raises(ValueError, match=re.escape("MissThreshold values must be positive")):
        MissThreshold(3.0, -1.0, 2.0)
    pred, gt, valid, heading = case([(0.0, 0.0)])
    with pytest.raises(ValueError, match="outside"):
        waymo_miss(pred[:, :20], gt[:20], valid[:20], heading[:20], FAST, AT_3S)
    with pytest.raises(ValueError, match="gt_heading"):
        waymo_miss(pred, gt, valid, heading[:5], FAST, AT_3S)
