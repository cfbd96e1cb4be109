"""The shared goal context's tile cut: which elements each tile of cells keeps, measured only around each
element, must equal measuring every (tile, element) pair."""

from __future__ import annotations

import numpy as np
import pytest

from densetnt_rt.pipeline.shared_context import TILE_M, ContextCache, _near_tiles
from densetnt_rt.vectorise.frame import TargetFrame


@pytest.mark.parametrize("radius_m", [3.0, 12.05, 25.05])
def test_the_tiles_near_each_element_are_those_within_the_radius_of_their_squares(radius_m):
    rng = np.random.default_rng(int(radius_m * 100))
    tiles = np.unique(rng.integers(-12, 12, size=(150, 2)), axis=0)
    xy = rng.uniform(-110.0, 110.0, size=(300, 2)).astype(np.float32)
    xy[:20] = (tiles[:20] * TILE_M).astype(np.float32)  # on tile corners: the boundary cases
    lo = (tiles * TILE_M)[:, None, :]
    d = np.maximum(np.maximum(lo - xy[None], xy[None] - (lo + TILE_M)), 0.0)  # every pair
    brute = (d * d).sum(-1) <= radius_m * radius_m
    near = _near_tiles(tiles, TILE_M, xy, radius_m)
    assert brute.any() and not brute.all()
    np.testing.assert_array_equal(near, brute)


def test_a_cell_the_cache_was_not_built_for_is_refused():
    feats = np.zeros((1, 3, 4, 8), np.float32)
    cache = ContextCache(
        feats, np.ones((1, 4), bool), TargetFrame(np.zeros(2), 0.0), 1.0, 10.0, [np.array([[0, 0], [1, 2]])]
    )
    np.testing.assert_array_equal(cache.slots(np.array([[1, 2], [0, 0]])), [1, 0])
    with pytest.raises(ValueError, match="outside the cells"):
        cache.slots(np.array([[5, 5]]))
