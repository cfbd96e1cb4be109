"""near_elements keeps every element within the radius of a goal (the cut is then exact), and few others."""

from __future__ import annotations

import numpy as np
import pytest

from densetnt_rt.pipeline.keys import cut_to_goals, near_elements


@pytest.mark.parametrize("seed", range(20))
def test_every_element_within_the_radius_is_kept(seed):
    rng = np.random.default_rng(seed)
    radius = float(rng.uniform(5.0, 40.0))
    points = rng.normal(0.0, 30.0, (int(rng.integers(1, 300)), 2)) + rng.uniform(-100, 100, 2)
    elements = rng.uniform(-200.0, 200.0, (500, 2))
    keep = near_elements(points, elements, radius)
    d = np.linalg.norm(elements[:, None] - points[None], axis=-1).min(1)
    assert keep[d <= radius].all()
    assert not keep[d > 3 * radius].any()  # a cell and its neighbours: nothing farther than 2 sqrt(2) radii


def test_cut_keeps_at_least_one_element_and_nothing_without_radius():
    feats = np.zeros((1, 3, 4, 8), np.float32)
    feats[0, :, :, -4:-2] = [[500.0, 500.0]] * 4  # every element far away
    pmask = np.ones((1, 4), bool)
    f, m = cut_to_goals(feats, pmask, np.zeros((1, 2, 2)), 25.0)
    assert f.shape[2] == m.shape[1] == 1 and not m.any()  # one padding key: the graph's sentinel answers
    f, m = cut_to_goals(feats, pmask, np.zeros((1, 2, 2)), 0.0)
    assert f is feats and m is pmask


def test_a_batch_is_cut_row_by_row_and_padded():
    rng = np.random.default_rng(3)
    feats = rng.normal(size=(2, 3, 40, 8)).astype(np.float32)
    feats[:, :, :, -4:-2] = rng.uniform(-100, 100, (2, 1, 40, 2))
    pmask = np.ones((2, 40), bool)
    points = np.stack([np.zeros((5, 2)), np.full((5, 2), 60.0)])
    f, m = cut_to_goals(feats, pmask, points, 20.0)
    for r in range(2):
        want = np.flatnonzero(near_elements(points[r], feats[r, 0, :, -4:-2], 20.0))
        np.testing.assert_array_equal(f[r, :, : len(want)], feats[r, :, want].transpose(1, 0, 2))
        assert m[r].sum() == len(want) and not m[r, len(want) :].any()
