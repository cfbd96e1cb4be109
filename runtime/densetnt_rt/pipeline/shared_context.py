"""The shared goal context of a scene (``model.goal_context: shared``): each goal cell's map context is computed
once and read by every target whose candidates hold the cell.

A model with the shared context scores a target's candidates from their position in its frame and the cell's
context, which no target enters (:mod:`densetnt_rt.backend`); with goals on the scene lattice
(``goals.lattice: scene``) neighbouring targets share most cells. The context of a cell depends only on the
elements within the model's goal radius of it, so computing it in square tiles of cells, each cut to the elements
within the radius of its square, gives every cell the same context whatever else is computed with it. What an
element gives a context (its keys: projections of its feature and pose) is computed once per stage and gathered
into every tile it reaches (about 50 at a 25 m radius). Contexts are computed when a target first asks for a
cell, per stage, in the scene encoder's row frame; several target threads may ask at once, each computing the
cells it claims first, side by side.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from densetnt_rt.backend import NUM_STAGES, SharedContext
from densetnt_rt.pipeline.cell_index import CellIndex
from densetnt_rt.vectorise.frame import TargetFrame

NEW, CLAIMED, DONE = 0, 1, 2  # a cell's state at a stage
TILE_M = 12.0  # side of the square tiles of cells computed in one padded row of a call
CUT_MARGIN_M = 0.05  # a tile keeps the elements within the radius + this of its square; the graph's mask decides


@dataclass(frozen=True)
class TargetCells:
    """One target's candidates as the shared context reads them: cells (G, 2) int64 world cells of the scene
    lattice, on_lattice (G,) bool (its own position is off it), off_world (G', 2) float64 the world positions
    of those off it, in order."""

    cells: np.ndarray
    on_lattice: np.ndarray
    off_world: np.ndarray


def cell_keys(cells: np.ndarray) -> np.ndarray:
    """(N, 2) int64 world lattice cells -> (N,) int64 keys (one per cell)."""
    return (cells[:, 0] << 32) + (cells[:, 1] & 0xFFFFFFFF)


def cells_of_keys(keys: np.ndarray) -> np.ndarray:
    """(N,) int64 keys of :func:`cell_keys` -> (N, 2) int64 the cells (the second coordinate sign-extended)."""
    return np.stack([keys >> 32, (keys << 32) >> 32], 1)


class ContextCache:
    """Goal contexts of one scene's cells, per stage.

    feats (1, S, P, E) float32 the scene row's encoded elements with their poses in ``frame`` (the row's frame) in
    the last 4 columns; pmask (1, P) bool; targets: per target its candidates (:class:`TargetCells`, cells of
    the scene lattice of ``spacing_m``); radius_m: the model's goal radius (> 0). Its rows ("slots"): the
    distinct cells in key order, then the targets' points off the lattice (their own positions), target by
    target; ``target_slots``: per target the (G_b,) int64 rows of its candidates. ``stored``: per stage cells'
    keys (sorted) and contexts kept from earlier frames of the same map (:mod:`~densetnt_rt.pipeline.map_stream`),
    which count as computed.
    """

    def __init__(
        self,
        feats: np.ndarray,
        pmask: np.ndarray,
        frame: TargetFrame,
        spacing_m: float,
        radius_m: float,
        targets: list[TargetCells],
        stored: list[tuple[np.ndarray, np.ndarray]] | None = None,
    ):
        if radius_m <= 0:
            raise ValueError("a shared goal context needs the model's goal radius (> 0)")
        self.feats, self.pmask, self.frame = feats, pmask, frame
        self.spacing_m, self.radius_m = spacing_m, radius_m
        self.hidden = feats.shape[-1] - 4
        on = [np.take(t.cells, np.flatnonzero(t.on_lattice), axis=0) for t in targets]  # per target, read once
        self.keys = np.unique(cell_keys(np.concatenate(on))) if on else np.zeros(0, np.int64)  # (U,) sorted
        self.cells = cells_of_keys(self.keys)  # (U, 2)
        world = np.concatenate([self.cells * spacing_m, *(t.off_world for t in targets)])
        self._points = self.frame.to_local(world).astype(np.float32)  # (U + X, 2) the row's frame
        tile_keys, tile = np.unique(cell_keys(np.floor(self._points / TILE_M).astype(np.int64)), return_inverse=True)
        self._tiles = cells_of_keys(tile_keys)  # (T, 2) the distinct tiles of the rows' points
        self._tile = tile.reshape(-1)  # (U + X,) each row's tile
        self._near: list[np.ndarray | None] = [None] * NUM_STAGES  # (T, P) bool per stage, on first use
        self._element_keys: list[np.ndarray | None] = [None] * NUM_STAGES  # (P, K) per stage, on first use
        n = len(self._points)
        self._values = [np.zeros((n, self.hidden), np.float32) for _ in range(NUM_STAGES)]
        self._state = [np.full(n, NEW, np.int8) for _ in range(NUM_STAGES)]  # NEW, CLAIMED or DONE
        self._changed = [threading.Condition() for _ in range(NUM_STAGES)]
        self.computed = [0] * NUM_STAGES  # cells computed per stage (a cell asked twice is computed once)
        for stage, (keys, values) in enumerate(stored or []):
            if len(keys) == 0:
                continue
            pos = np.minimum(np.searchsorted(keys, self.keys), len(keys) - 1)
            hit = np.flatnonzero(keys[pos] == self.keys)
            self._values[stage][hit] = values[pos[hit]]
            self._state[stage][hit] = DONE
        self.target_slots, extra = [], len(self.keys)
        for t, cells_on in zip(targets, on):
            rows = np.empty(len(t.on_lattice), np.int64)
            rows[t.on_lattice] = self.slots(cells_on)
            rows[~t.on_lattice] = extra + np.arange(len(t.off_world))
            extra += len(t.off_world)
            self.target_slots.append(rows)

    def lattice_done(self, stage: int) -> tuple[np.ndarray, np.ndarray]:
        """The lattice cells whose context at ``stage`` is known: keys (N,) sorted int64, contexts (N, H)."""
        n = len(self.keys)
        done = np.flatnonzero(self._state[stage][:n] == DONE)
        return self.keys[done], self._values[stage][done]

    def slots(self, cells: np.ndarray) -> np.ndarray:
        """(N, 2) int64 world cells (each one the cache was built for) -> (N,) int64 their rows in the cache."""
        q = cell_keys(cells)
        pos = np.minimum(np.searchsorted(self.keys, q), max(len(self.keys) - 1, 0))
        if len(q) and (len(self.keys) == 0 or (self.keys[pos] != q).any()):
            raise ValueError("a goal cell outside the cells the shared goal context was built for")
        return pos

    def lookup(self, backend: SharedContext, stage: int, slots: np.ndarray) -> np.ndarray:
        """(N,) int64 rows (``target_slots``) -> (N, H) float32 their context at ``stage``; ``backend`` (the
        caller's) computes the cells nobody has asked for before. Target threads asking at once each claim the
        cells no other has and compute them side by side, outside the stage's lock (only the stage's element keys,
        once, are computed under it); a cell another thread claimed is waited for, and claimed again should that
        thread fail."""
        state, changed = self._state[stage], self._changed[stage]
        while True:
            with changed:
                pending = slots[state[slots] != DONE]
                if len(pending) == 0:
                    return np.take(self._values[stage], slots, axis=0)
                new = np.unique(pending[state[pending] == NEW])
                if len(new) == 0:
                    changed.wait()
                    continue
                self._prepare(backend, stage)  # before claiming: a failure here leaves nothing claimed
                state[new] = CLAIMED
            try:
                values = self._compute(backend, stage, new)
                with changed:
                    self._values[stage][new] = values
                    state[new] = DONE
                    self.computed[stage] += len(new)
                    changed.notify_all()
            except BaseException:
                with changed:
                    state[new[state[new] == CLAIMED]] = NEW
                    changed.notify_all()
                raise

    def _prepare(self, backend: SharedContext, stage: int) -> None:
        """Each element's keys and the elements each tile keeps, once per stage (under the stage's lock)."""
        if self._element_keys[stage] is None or self._near[stage] is None:
            xy = self.feats[0, stage, :, -4:-2]
            near = _near_tiles(self._tiles, TILE_M, xy, self.radius_m + CUT_MARGIN_M) & self.pmask[0][None]
            self._element_keys[stage] = backend.context_keys(np.array([stage], np.int64), self.feats[:, stage])[0]
            self._near[stage] = near

    def _compute(self, backend: SharedContext, stage: int, slots: np.ndarray) -> np.ndarray:
        """(N,) distinct cache rows -> (N, H) their contexts (:meth:`_contexts` of their points and tiles)."""
        near = self._near[stage]
        assert near is not None  # _prepare ran
        return self._contexts(backend, stage, self._points[slots], self._tile[slots], near)

    def _contexts(
        self, backend: SharedContext, stage: int, points: np.ndarray, tile_of: np.ndarray, near: np.ndarray
    ) -> np.ndarray:
        """points (N, 2) float32 in the row's frame, tile_of (N,) each one's row of near (T, P) bool (the
        elements each tile keeps) -> (N, H): tiles of points, each with the keys of the elements within the
        radius of its square, in a few padded calls of tiles with similar numbers of elements. Every element's
        keys come from one context_keys call per stage (:meth:`_prepare`), however many tiles it reaches."""
        element_keys = self._element_keys[stage]
        assert element_keys is not None  # _prepare ran
        tiles, tile = np.unique(tile_of, return_inverse=True)  # the tiles of these points
        order = np.argsort(tile, kind="stable")
        starts = np.searchsorted(tile[order], np.arange(len(tiles)))
        rank = np.empty(len(points), np.int64)
        rank[order] = np.arange(len(points)) - starts[tile[order]]  # each point's place in its tile
        sizes = np.bincount(tile, minlength=len(tiles))
        counts = near[tiles].sum(1)
        out = np.empty((len(points), self.hidden), np.float32)
        by_size = np.argsort(counts, kind="stable")
        for chunk in _chunks(counts[by_size]):
            rows = by_size[chunk]  # tiles (into ``tiles``) of this call
            at = np.full(len(tiles), -1, np.int64)
            at[rows] = np.arange(len(rows))
            mine = at[tile] >= 0  # the points of these tiles
            goals = np.zeros((len(rows), int(sizes[rows].max()), 2), np.float32)
            goals[at[tile[mine]], rank[mine]] = points[mine]
            t_i, e_i = np.nonzero(near[tiles[rows]])  # row-major: each tile's elements in order
            e_rank = np.arange(len(t_i)) - np.searchsorted(t_i, t_i)
            keys = np.zeros((len(rows), max(1, int(counts[rows].max())), element_keys.shape[-1]), np.float32)
            mask = np.zeros(keys.shape[:2], bool)
            keys[t_i, e_rank], mask[t_i, e_rank] = np.take(element_keys, e_i, axis=0), True
            context = backend.goal_context(np.array([stage], np.int64), goals, keys, mask)  # (T', G', H)
            flat = at[tile[mine]] * context.shape[1] + rank[mine]  # each point's row of the call, flattened
            out[mine] = np.take(context.reshape(-1, self.hidden), flat, axis=0)
        return out


def _near_tiles(tiles: np.ndarray, side_m: float, xy: np.ndarray, radius_m: float) -> np.ndarray:
    """(T, P) bool: points ``xy`` (P, 2) within ``radius_m`` of the squares [tile, tile + 1] * side_m of the
    distinct ``tiles`` (T, 2) int64; only the tiles around each point are measured, per axis and then summed."""
    near = np.zeros((len(tiles), len(xy)), bool)
    if len(tiles) == 0 or len(xy) == 0:
        return near
    ids = CellIndex.of(tiles, np.arange(len(tiles)))
    reach = int(np.floor(radius_m / side_m)) + 1  # a tile whose gap is exactly the radius counts
    xy64 = xy.astype(np.float64)[:, :, None]  # (P, 2, 1)
    axis = np.floor(xy / side_m).astype(np.int64)[:, :, None] + np.arange(-reach, reach + 1)  # (P, 2, W) tiles
    start = axis * side_m
    gap = np.maximum(np.maximum(start - xy64, xy64 - (start + side_m)), 0.0)  # (P, 2, W) per axis
    p_i, a_i, b_i = np.nonzero(gap[:, 0, :, None] ** 2 + gap[:, 1, None, :] ** 2 <= radius_m * radius_m)
    t_i = ids.find(np.stack([axis[p_i, 0, a_i], axis[p_i, 1, b_i]], -1))
    near[t_i[t_i >= 0], p_i[t_i >= 0]] = True
    return near


def _chunks(sorted_counts: np.ndarray, waste: float = 1.5) -> list[slice]:
    """Runs of tiles (ascending element counts) whose largest count is at most ``waste`` x their smallest."""
    out, start = [], 0
    for i in range(1, len(sorted_counts) + 1):
        if i == len(sorted_counts) or sorted_counts[i] > waste * max(1, sorted_counts[start]):
            out.append(slice(start, i))
            start = i
    return out
