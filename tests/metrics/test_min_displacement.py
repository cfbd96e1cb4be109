"""minADE / minFDE in the Waymo, Argoverse 1 and Argoverse 2 conventions, against hand values."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from densetnt_rt.metrics import (
    batch_min_ade_fde_av1,
    batch_min_ade_fde_av2,
    batch_waymo_min_ade_fde,
    measured_steps,
    min_ade_fde_av1,
    min_ade_fde_av2,
    waymo_min_ade,
    waymo_min_fde,
)

T = 80


def straight_gt(t: int = T) -> np.ndarray:
    """(t, 2): 1 m per step along +x, starting one step after the origin."""
    return np.stack([np.arange(1.0, t + 1), np.zeros(t)], axis=-1)


def test_two_modes_offset_1_and_3_m() -> None:
    gt = straight_gt()
    pred = np.stack([gt + [0.0, 1.0], gt + [0.0, 3.0]])
    valid = np.ones(T, bool)
    assert waymo_min_fde(pred, gt, valid, 79) == pytest.approx(1.0)
    assert waymo_min_ade(pred, gt, valid, 79) == pytest.approx(1.0)
    assert min_ade_fde_av1(pred, gt) == pytest.approx((1.0, 1.0))
    assert min_ade_fde_av2(pred, gt) == pytest.approx((1.0, 1.0))


def test_waymo_ade_skips_invalid_steps_and_fde_needs_the_measured_step() -> None:
    gt = straight_gt(10)
    pred = (gt + np.stack([np.zeros(10), np.arange(10.0)], axis=-1))[None]  # error t at step t
    valid = np.ones(10, bool)
    valid[[1, 3]] = False
    # steps 0..4 valid: 0, 2, 4 -> mean 2.0; step 4 valid -> FDE 4.0
    assert waymo_min_ade(pred, gt, valid, 4) == pytest.approx(2.0)
    assert waymo_min_fde(pred, gt, valid, 4) == pytest.approx(4.0)
    # step 3 invalid -> FDE NaN but ADE over steps 0, 2 = 1.0
    assert math.isnan(waymo_min_fde(pred, gt, valid, 3))
    assert waymo_min_ade(pred, gt, valid, 3) == pytest.approx(1.0)


def test_no_valid_step_gives_nan() -> None:
    gt = straight_gt(10)
    pred = gt[None] + 1.0
    valid = np.zeros(10, bool)
    assert math.isnan(waymo_min_ade(pred, gt, valid, 9))
    assert math.isnan(waymo_min_fde(pred, gt, valid, 9))


def test_waymo_min_is_per_metric_over_modes() -> None:
    gt = straight_gt(2)
    pred = np.stack([gt + [[0, 0], [0, 2]], gt + [[0, 4], [0, 1]]]).astype(float)
    valid = np.ones(2, bool)
    assert waymo_min_ade(pred, gt, valid, 1) == pytest.approx(1.0)  # mode 0: (0 + 2) / 2
    assert waymo_min_fde(pred, gt, valid, 1) == pytest.approx(1.0)  # mode 1


def test_stride_uses_the_2hz_steps() -> None:
    assert measured_steps(29, 5).tolist() == [4, 9, 14, 19, 24, 29]
    assert measured_steps(3).tolist() == [0, 1, 2, 3]
    with pytest.raises(ValueError, match=re.escape("stride 5 does not divide horizon_step + 1 = 29")):
        measured_steps(28, 5)
    gt = straight_gt(30)
    pred = (gt + np.stack([np.zeros(30), np.arange(30.0)], axis=-1))[None]
    assert waymo_min_ade(pred, gt, np.ones(30, bool), 29, stride=5) == pytest.approx((4 + 9 + 14 + 19 + 24 + 29) / 6)


def test_av1_takes_ade_of_min_fde_mode_av2_independent() -> None:
    gt = straight_gt(2)
    pred = np.stack([gt + [[0, 0], [0, 2]], gt + [[0, 4], [0, 1]]]).astype(float)
    # mode 0: ADE 1.0, FDE 2.0; mode 1: ADE 2.5, FDE 1.0
    assert min_ade_fde_av1(pred, gt) == pytest.approx((2.5, 1.0))
    assert min_ade_fde_av2(pred, gt) == pytest.approx((1.0, 1.0))


def test_batch_matches_per_sample() -> None:
    rng = np.random.default_rng(0)
    pred = rng.normal(size=(4, 3, 12, 2))
    gt = rng.normal(size=(4, 12, 2))
    valid = rng.random((4, 12)) > 0.3
    ade, fde = batch_waymo_min_ade_fde(pred, gt, valid, 11)
    for b in range(4):
        np.testing.assert_allclose(ade[b], waymo_min_ade(pred[b], gt[b], valid[b], 11), equal_nan=True)
        np.testing.assert_allclose(fde[b], waymo_min_fde(pred[b], gt[b], valid[b], 11), equal_nan=True)
    a1, f1, best = batch_min_ade_fde_av1(pred, gt)
    a2, f2 = batch_min_ade_fde_av2(pred, gt)
    np.testing.assert_allclose(f1, f2)
    assert np.all(a2 <= a1 + 1e-12)
    assert best.shape == (4,)


def test_shape_errors() -> None:
    with pytest.raises(ValueError, match="pred"):
        waymo_min_fde(np.zeros((5, 2)), np.zeros((5, 2)), np.ones(5, bool), 4)
    with pytest.raises(ValueError, match="gt_valid"):
        waymo_min_fde(np.zeros((1, 5, 2)), np.zeros((5, 2)), np.ones(4, bool), 4)
    with pytest.raises(ValueError, match="outside"):
        waymo_min_fde(np.zeros((1, 5, 2)), np.zeros((5, 2)), np.ones(5, bool), 5)
