"""The shared goal context of a scene (``model.goal_context: shared``): each goal cell's map context is computed
once and read by every target whose candidates hold the cell.

A model with the shared context scores a target's candidates from their position in its frame and the cell's
context, which no target enters (:mod:`densetnt_rt.backend`); with goals on the scene lattice
(``goals.lattice: scene``) neighbouring targets share most cells. The context of a cell depends only on the
elements within the model's goal radius of it, so computing it in square tiles of cells, each cut to the elements
within the radius of its square, gives every cell the same context whatever else is computed with it. What an
element gives a context (its keys: projections of its feature and pose) is computed once per stage and gathered
into every tile it reaches (about 50 at a 25 m radius). Contexts are computed when a target first asks for a
cell, per stage, in the scene encoder's row frame; several target threads may ask at once (one lock per stage).
"""

from __future__ import annotations

import threading

import numpy as np

from densetnt_rt.backend import NUM_STAGES, SharedContext
from densetnt_rt.vectorise.frame import TargetFrame

TILE_M = 8.0  # side of the square tiles of cells computed in one padded row of a call
CUT_MARGIN_M = 0.05  # a tile keeps the elements within the radius + this of its square; the graph's mask decides
OFF_LATTICE_CELLS = 1e-3  # a candidate farther than this (in cells) from a lattice point is not on the lattice


def cell_keys(cells: np.ndarray) -> np.ndarray:
    """(N, 2) int64 world lattice cells -> (N,) int64 keys (one per cell)."""
    return (cells[:, 0] << 32) + (cells[:, 1] & 0xFFFFFFFF)


def world_cells(points: np.ndarray, frame: TargetFrame, spacing_m: float) -> np.ndarray | None:
    """(N, 2) float32 candidates in ``frame`` -> (N, 2) int64 world cells of the scene lattice, or None when one
    is not a lattice point (a sparse anchor, the lone fallback point): such a target keeps its own calls."""
    grid = frame.to_world(points.astype(np.float64)) / spacing_m
    cells = np.round(grid)
    if np.abs(grid - cells).max(initial=0.0) > OFF_LATTICE_CELLS:
        return None
    return cells.astype(np.int64)


class ContextCache:
    """Goal contexts of one scene's cells, per stage.

    feats (1, S, P, E) float32 the scene row's encoded elements with their poses
    in ``frame`` (the row's frame) in the last 4 columns; pmask (1, P) bool; spacing_m: the goal lattice's;
    radius_m: the model's goal radius (> 0).
    """

    def __init__(self, feats: np.ndarray, pmask: np.ndarray, frame: TargetFrame, spacing_m: float, radius_m: float):
        if radius_m <= 0:
            raise ValueError("a shared goal context needs the model's goal radius (> 0)")
        self.feats, self.pmask, self.frame = feats, pmask, frame
        self.spacing_m, self.radius_m = spacing_m, radius_m
        self.hidden = feats.shape[-1] - 4
        self._element_keys: list[np.ndarray | None] = [None] * NUM_STAGES  # (P, K) per stage, on first use
        self._keys = [np.zeros(0, np.int64) for _ in range(NUM_STAGES)]
        self._values = [np.zeros((0, self.hidden), np.float32) for _ in range(NUM_STAGES)]
        self._locks = [threading.Lock() for _ in range(NUM_STAGES)]
        self.computed = [0] * NUM_STAGES  # cells computed per stage (a cell asked twice is computed once)

    def lookup(self, backend: SharedContext, stage: int, cells: np.ndarray) -> np.ndarray:
        """(N, 2) int64 world cells -> (N, H) float32 their context at ``stage``; ``backend`` (the caller's)
        computes the cells not asked for before."""
        q = cell_keys(cells)
        with self._locks[stage]:
            keys, values = self._keys[stage], self._values[stage]
            pos = np.searchsorted(keys, q)
            found = pos < len(keys)
            found[found] = keys[pos[found]] == q[found]
            if not found.all():
                new_keys, first = np.unique(q[~found], return_index=True)
                new_values = self._compute(backend, stage, cells[~found][first])
                keys = np.concatenate([keys, new_keys])
                order = np.argsort(keys, kind="stable")
                keys, values = keys[order], np.concatenate([values, new_values])[order]
                self._keys[stage], self._values[stage] = keys, values
                self.computed[stage] += len(new_keys)
                pos = np.searchsorted(keys, q)
            return values[pos]

    def _compute(self, backend: SharedContext, stage: int, cells: np.ndarray) -> np.ndarray:
        """(N, 2) int64 distinct cells -> (N, H): tiles of cells, each with the keys of the elements within the
        radius of its square, in a few padded calls of tiles with similar numbers of elements. Every element's
        keys come from one context_keys call per stage, however many tiles it reaches."""
        pts = self.frame.to_local(cells * self.spacing_m).astype(np.float32)  # the row's frame
        tiles, tile = np.unique(np.floor(pts / TILE_M).astype(np.int64), axis=0, return_inverse=True)
        tile = tile.reshape(-1)
        order = np.argsort(tile, kind="stable")
        groups = np.split(order, np.flatnonzero(np.diff(tile[order])) + 1)
        near = _near_squares(tiles * TILE_M, TILE_M, self.feats[0, stage, :, -4:-2], self.radius_m + CUT_MARGIN_M)
        near &= self.pmask[0][None]  # (T, P) bool
        element_keys = self._element_keys[stage]
        if element_keys is None:  # each element's part, once per stage (the caller holds the stage's lock)
            element_keys = backend.context_keys(np.array([stage], np.int64), self.feats[:, stage])[0]
            self._element_keys[stage] = element_keys
        out = np.empty((len(cells), self.hidden), np.float32)
        counts = near.sum(1)
        by_size = np.argsort(counts, kind="stable")
        for chunk in _chunks(counts[by_size]):
            rows = by_size[chunk]
            g_max, p_max = max(len(groups[r]) for r in rows), max(1, int(counts[rows].max()))
            goals = np.zeros((len(rows), g_max, 2), np.float32)
            keys = np.zeros((len(rows), p_max, element_keys.shape[-1]), np.float32)
            mask = np.zeros((len(rows), p_max), bool)
            for i, r in enumerate(rows):
                g, e = groups[r], np.flatnonzero(near[r])
                goals[i, : len(g)] = pts[g]
                keys[i, : len(e)] = element_keys[e]
                mask[i, : len(e)] = True
            context = backend.goal_context(np.array([stage], np.int64), goals, keys, mask)  # (T', G', H)
            for i, r in enumerate(rows):
                out[groups[r]] = context[i, : len(groups[r])]
        return out


def _near_squares(corner: np.ndarray, side_m: float, xy: np.ndarray, radius_m: float) -> np.ndarray:
    """(T, P) bool: points ``xy`` (P, 2) within ``radius_m`` of the squares [corner, corner + side_m] (T, 2)."""
    lo = corner[:, None, :]
    d = np.maximum(np.maximum(lo - xy[None], xy[None] - (lo + side_m)), 0.0)  # (T, P, 2)
    return (d * d).sum(-1) <= radius_m * radius_m


def _chunks(sorted_counts: np.ndarray, waste: float = 1.5) -> list[slice]:
    """Runs of tiles (ascending element counts) whose largest count is at most ``waste`` x their smallest."""
    out, start = [], 0
    for i in range(1, len(sorted_counts) + 1):
        if i == len(sorted_counts) or sorted_counts[i] > waste * max(1, sorted_counts[start]):
            out.append(slice(start, i))
            start = i
    return out
