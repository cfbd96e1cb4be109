"""The shared goal context's cache: which elements each tile of cells keeps (measured only around each element,
it must equal measuring every pair), and target threads asking at once computing their own cells side by side."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from densetnt_rt.pipeline.shared_context import TILE_M, ContextCache, TargetCells, _near_tiles
from densetnt_rt.vectorise.frame import TargetFrame


@pytest.mark.parametrize("radius_m", [3.0, 8.0, 12.05, 16.0, 25.05])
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
    target = TargetCells(np.array([[0, 0], [1, 2]]), np.ones(2, bool), np.zeros((0, 2)))
    cache = ContextCache(feats, np.ones((1, 4), bool), TargetFrame(np.zeros(2), 0.0), 1.0, 10.0, [target])
    np.testing.assert_array_equal(cache.slots(np.array([[1, 2], [0, 0]])), [1, 0])
    with pytest.raises(ValueError, match="outside the cells"):
        cache.slots(np.array([[5, 5]]))


HIDDEN = 4


class FakeContext:
    """goal_context: each goal's context is (x, y, x, y) of its point; every call first meets the other thread at
    ``barrier`` (so two calls must be in flight at once), and the call of the thread named ``fail`` raises."""

    def __init__(self, barrier: threading.Barrier, fail: str = "") -> None:
        self.barrier, self.fail, self.calls = barrier, fail, 0

    def context_keys(self, stage, element_features):
        return np.zeros((1, element_features.shape[1], 5), np.float32)

    def goal_context(self, stage, goals, keys, mask):
        self.calls += 1
        self.barrier.wait()
        if threading.current_thread().name == self.fail:
            raise RuntimeError("the onnxruntime call failed")
        return np.concatenate([goals, goals], -1)


def _cache() -> ContextCache:
    feats = np.zeros((1, 3, 6, HIDDEN + 4), np.float32)
    feats[0, :, :, -4:-2] = np.arange(12, dtype=np.float32).reshape(6, 2)  # element positions
    cells = [np.stack([np.arange(0, 10), np.zeros(10, int)], 1), np.stack([np.arange(5, 15), np.zeros(10, int)], 1)]
    targets = [TargetCells(c, np.ones(len(c), bool), np.zeros((0, 2))) for c in cells]
    return ContextCache(feats, np.ones((1, 6), bool), TargetFrame(np.zeros(2), 0.3), 1.0, 10.0, targets)


def _ask(cache: ContextCache, backend, cells: dict, fail: str = "") -> tuple[dict, dict]:
    out, errors = {}, {}

    def run(name: str) -> None:
        try:
            out[name] = cache.lookup(backend, 1, cache.slots(cells[name]))
        except RuntimeError as e:
            errors[name] = e

    threads = [threading.Thread(target=run, args=(n,), name=n) for n in cells]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10)
    return out, errors


def test_two_targets_compute_their_own_cells_side_by_side_and_share_the_rest():
    cache = _cache()
    cells = {
        "a": np.stack([np.arange(0, 10), np.zeros(10, int)], 1),
        "b": np.stack([np.arange(5, 15), np.zeros(10, int)], 1),
    }
    backend = FakeContext(threading.Barrier(2, timeout=5))  # a lock held over the call would break the barrier
    out, errors = _ask(cache, backend, cells)
    assert not errors and backend.calls == 2
    assert cache.computed[1] == 15  # each cell once: the overlap by whichever thread claimed it first
    for name, c in cells.items():
        pts = cache._points[cache.slots(c)]
        np.testing.assert_array_equal(out[name], np.concatenate([pts, pts], -1))


def test_a_cell_whose_claimant_failed_is_computed_by_the_thread_waiting_for_it():
    cache = _cache()
    cells = {
        "a": np.stack([np.arange(0, 10), np.zeros(10, int)], 1),
        "b": np.stack([np.arange(5, 15), np.zeros(10, int)], 1),
    }
    barrier = threading.Barrier(2, timeout=5)
    backend = FakeContext(barrier, fail="a")
    original = backend.goal_context

    def once_met(*args):  # the barrier only for the first two calls (the retry runs alone)
        if backend.calls >= 2:
            backend.barrier = threading.Barrier(1)
        return original(*args)

    backend.goal_context = once_met  # type: ignore[method-assign]
    out, errors = _ask(cache, backend, cells)
    assert set(errors) == {"a"} and set(out) == {"b"}
    pts = cache._points[cache.slots(cells["b"])]
    np.testing.assert_array_equal(out["b"], np.concatenate([pts, pts], -1))
    assert cache.computed[1] == 10  # b's own 5 and then the 5 a had claimed; a's other 5 were never asked again


class FailingKeys(FakeContext):
    """context_keys raises on its first call only."""

    def __init__(self) -> None:
        super().__init__(threading.Barrier(1))
        self.key_calls = 0

    def context_keys(self, stage, element_features):
        self.key_calls += 1
        if self.key_calls == 1:
            raise RuntimeError("the onnxruntime call failed")
        return super().context_keys(stage, element_features)


def test_a_failure_before_any_cell_is_claimed_leaves_the_cells_free():
    cache = _cache()
    backend = FailingKeys()
    slots = cache.slots(np.stack([np.arange(0, 10), np.zeros(10, int)], 1))
    with pytest.raises(RuntimeError):
        cache.lookup(backend, 1, slots)
    assert (cache._state[1] == 0).all()  # nothing left claimed: the next caller is not left waiting
    out = cache.lookup(backend, 1, slots)
    pts = cache._points[slots]
    np.testing.assert_array_equal(out, np.concatenate([pts, pts], -1))
