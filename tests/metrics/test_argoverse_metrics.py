"""Argoverse minADE / minFDE / MR / brier-minFDE at K modes, against hand values."""

from __future__ import annotations

import re

import numpy as np
import pytest

from densetnt_rt.metrics import argoverse_metrics, batch_argoverse_metrics, top_k_modes

T = 60


def gt_line() -> np.ndarray:
    return np.stack([np.arange(1.0, T + 1), np.zeros(T)], axis=-1)


def offset_modes(*lateral: float) -> np.ndarray:
    gt = gt_line()
    return np.stack([gt + [0.0, d] for d in lateral])


def test_brier_uses_the_normalised_probability_of_the_min_fde_mode() -> None:
    r = argoverse_metrics(offset_modes(1.0, 3.0), np.array([0.3, 0.7]), gt_line())
    assert (r.min_ade, r.min_fde, r.miss) == pytest.approx((1.0, 1.0, 0.0))
    assert r.brier_min_fde == pytest.approx(1.0 + 0.7**2)
    unnormalised = argoverse_metrics(offset_modes(1.0, 3.0), np.array([3.0, 7.0]), gt_line())
    assert unnormalised.brier_min_fde == pytest.approx(1.49)


def test_miss_is_strictly_beyond_2_m() -> None:
    assert argoverse_metrics(offset_modes(2.0), np.ones(1), gt_line()).miss == 0.0
    assert argoverse_metrics(offset_modes(2.5), np.ones(1), gt_line()).miss == 1.0


def test_only_the_k_most_probable_modes_count() -> None:
    pred, probs = offset_modes(1.0, 3.0), np.array([0.3, 0.7])
    r = argoverse_metrics(pred, probs, gt_line(), k=1)
    assert (r.min_fde, r.miss, r.brier_min_fde) == pytest.approx((3.0, 1.0, 3.0))


def test_zero_probabilities_become_uniform() -> None:
    r = argoverse_metrics(offset_modes(1.0, 3.0), np.zeros(2), gt_line())
    assert r.brier_min_fde == pytest.approx(1.25)


def test_av1_and_av2_min_ade() -> None:
    gt = gt_line()
    ramp = np.stack([np.zeros(T), np.linspace(0.0, 2.0, T)], axis=-1)  # ADE 1.0, FDE 2.0
    pred = np.stack([gt + ramp, gt + [0.0, 1.5]])  # second: ADE 1.5, FDE 1.5
    av1 = argoverse_metrics(pred, np.array([0.5, 0.5]), gt, version="av1")
    av2 = argoverse_metrics(pred, np.array([0.5, 0.5]), gt, version="av2")
    assert (av1.min_ade, av1.min_fde) == pytest.approx((1.5, 1.5))
    assert (av2.min_ade, av2.min_fde) == pytest.approx((1.0, 1.5))


def test_top_k_modes_sorts_and_normalises() -> None:
    pred = np.arange(8.0)[None, :, None, None] * np.ones((1, 8, 3, 2))
    probs = np.array([[1.0, 8.0, 2.0, 7.0, 3.0, 6.0, 4.0, 5.0]])
    p, w = top_k_modes(pred, probs, k=6)
    assert p[0, :, 0, 0].tolist() == [1.0, 3.0, 5.0, 7.0, 6.0, 4.0]
    np.testing.assert_allclose(w[0], np.array([8.0, 7.0, 6.0, 5.0, 4.0, 3.0]) / 33.0)
    with pytest.raises(ValueError, match=re.escape("probs must be non-negative")):
        top_k_modes(pred, -probs)


def test_batch_matches_per_sample() -> None:
    rng = np.random.default_rng(2)
    pred = rng.normal(size=(5, 8, T, 2)).cumsum(axis=2)
    gt = rng.normal(size=(5, T, 2)).cumsum(axis=1)
    probs = rng.random((5, 8))
    out = batch_argoverse_metrics(pred, probs, gt)
    for b in range(5):
        r = argoverse_metrics(pred[b], probs[b], gt[b])
        assert (out["minADE"][b], out["minFDE"][b], out["MR"][b], out["brier_minFDE"][b]) == pytest.approx(
            (r.min_ade, r.min_fde, r.miss, r.brier_min_fde)
        )
