"""NMS on the relevant candidates only (those within ln(G) + 16 nats of a row's best) picks the same goals as
NMS on all of them, with suppressed masses within 1.2e-7 of the best candidate's probability."""

from __future__ import annotations

import numpy as np
import pytest

from densetnt_rt.pipeline import DecodeConfig, nms_goals
from densetnt_rt.pipeline.nms import keep_relevant, negligible_margin_nats
from densetnt_rt.pipeline.pipeline import _nms


def _grid(g: int) -> np.ndarray:
    side = int(np.ceil(np.sqrt(g)))
    xy = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)[:g]
    return xy.astype(np.float64)


@pytest.mark.parametrize("sharpness", [0.3, 1.0, 3.0])
def test_pruned_nms_matches_full_nms(sharpness):
    rng = np.random.default_rng(int(sharpness * 10))
    b, m, g, n = 3, 5, 4000, 6
    pts = np.stack([_grid(g)] * b)  # (B, G, 2)
    mask = np.ones((b, g), bool)
    mask[1, 3000:] = False  # a target with fewer candidates
    centres = rng.uniform(0, 60, (b, m, 1, 2))
    logits = -sharpness * np.linalg.norm(pts[:, None] - centres, axis=-1) + rng.normal(0, 0.3, (b, m, g))
    rows = mask[:, None] & (np.linalg.norm(pts[:, None] - centres, axis=-1) < 40.0)  # (B, M, G): each row's reach
    logits = np.where(rows, logits, -np.inf)
    lp = (
        logits
        - np.log(np.exp(logits - logits.max(-1, keepdims=True)).sum(-1, keepdims=True))
        - logits.max(-1, keepdims=True)
    )
    radius = np.array([2.0, 3.5, 6.0])
    idx, score = _nms(lp, pts, rows, n, radius, DecodeConfig())
    rows_pts = np.repeat(pts, m, axis=0)
    ref_idx, ref_score = nms_goals(
        lp.reshape(b * m, g), rows_pts, rows.reshape(b * m, g), n, np.repeat(radius, m), "mass"
    )
    assert np.array_equal(idx.reshape(b * m, n), ref_idx)
    # the dropped candidates hold less than e^-16 of the best one's probability in all: the suppressed mass of
    # every pick is exact to that, in probability (a pick of mass 1e-7 may differ in its log)
    np.testing.assert_allclose(np.exp(score.reshape(b * m, n)), np.exp(ref_score), rtol=0, atol=1.2e-7)


def test_peaky_rows_are_cut_and_flat_rows_are_not():
    g = 5000
    flat = np.full((2, g), -np.log(g))
    assert keep_relevant(flat, np.ones((2, g), bool), 6) is None
    peaky = -np.arange(g, dtype=np.float64)[None].repeat(2, 0)  # one nat per candidate
    keep = keep_relevant(peaky, np.ones((2, g), bool), 6)
    assert keep.shape == (2, max(256, int(negligible_margin_nats(g)) + 1))
    assert set(keep[0]) == set(range(keep.shape[1]))


def test_points_shared_by_the_rows_give_the_same_picks_as_repeated_points():
    rng = np.random.default_rng(3)
    r, g = 7, 900
    pts = _grid(g)[None]  # (1, G, 2)
    lp = rng.normal(0, 2.0, (r, g))
    lp -= np.log(np.exp(lp).sum(1, keepdims=True))
    mask = rng.random((r, g)) < 0.9
    radius = rng.uniform(1.0, 5.0, r)
    shared = nms_goals(lp, pts, mask, 6, radius)
    repeated = nms_goals(lp, np.repeat(pts, r, axis=0), mask, 6, radius)
    assert np.array_equal(shared[0], repeated[0])
    np.testing.assert_array_equal(shared[1], repeated[1])


def test_a_row_picks_the_same_whichever_rows_share_its_call():
    """The cut's width is set by the call's widest row: a sharp row that runs out of free candidates within a
    narrow cut must still get the picks of NMS over all of its candidates (free ones far away, not the
    suppressed ones next to its mode)."""
    xs, ys = np.meshgrid(np.arange(-2.0, 2.5, 1.0), np.arange(0.0, 200.0, 1.0), indexing="ij")
    pts = np.stack([xs.ravel(), ys.ravel()], -1)[None]  # (1, G, 2): a 4 m x 200 m lane at 1 m
    g = pts.shape[1]
    d2 = (pts[0, :, 1] - 100.0) ** 2
    rows_lp = np.stack([-d2 / 30.0, -d2 / 30.0, -d2 / 3000.0])  # sharp, sharp, broad
    rows_lp = rows_lp - np.log(np.exp(rows_lp).sum(1, keepdims=True))
    mask = np.ones((1, 3, g), bool)
    cfg, radius = DecodeConfig(), np.array([[17.0, 17.0, 17.0]])
    alone, alone_s = _nms(rows_lp[None, :2], pts, mask[:, :2], 6, radius[:, :2], cfg)  # two sharp rows: narrow cut
    mixed, mixed_s = _nms(rows_lp[None, [0, 2]], pts, mask[:, :2], 6, radius[:, :2], cfg)  # beside a broad row
    full, full_s = nms_goals(rows_lp[:1], pts, mask[0, :1], 6, radius[0, :1], "mass")
    np.testing.assert_array_equal(alone[0, 0], full[0])
    np.testing.assert_array_equal(mixed[0, 0], full[0])
    np.testing.assert_allclose(alone_s[0, 0], full_s[0], atol=1e-6)
    assert np.ptp(pts[0, full[0], 1]) > 60.0  # the later picks are the far free candidates
