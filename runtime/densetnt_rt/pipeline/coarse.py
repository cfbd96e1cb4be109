"""Coarse-to-fine goal scoring (``decode.coarse_stride`` > 1): each stage scores a sub-lattice of a target's
candidates, every ``stride``-th cell along both axes, and the chosen goals are then moved to the best 1-lattice
cell around them (:func:`~densetnt_rt.pipeline.pipeline.decode`).

The paper scores every 1 m cell; most of the scorer's and the goal context's work goes to cells far from any
chosen goal. A coarse cell stands for the fine cells within ``stride // 2`` cells of it (Chebyshev), so every fine
candidate is represented: a fine cell with no coarse candidate around it (a lane's one-cell fringe, the edge of
the submap) is scored itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt_rt.pipeline.cell_index import CellIndex


@dataclass(frozen=True)
class CoarseLattice:
    """The coarse sub-lattice of B targets' candidates: scored (B, G) bool the candidates each stage scores;
    parent (B, G) int64 the scored candidate each candidate is represented by (itself when scored), the nearest
    of its window; and per target its real candidates' cells, on_lattice flags and an index of the cells of
    those on the lattice, for :meth:`window`. Padded candidates are their
    own parents and never scored; a candidate off the lattice (a target's own position) is scored, its own
    parent and its own window."""

    stride: int
    scored: np.ndarray
    parent: np.ndarray
    cells: tuple[np.ndarray, ...]
    on_lattice: tuple[np.ndarray, ...]
    grids: tuple[CellIndex, ...]

    def window(self, picks: np.ndarray) -> np.ndarray:
        """picks (B, K) int64 candidates -> (B, K, W) int64 the candidates within ``stride // 2`` cells of each
        (Chebyshev), the pick itself first, then by distance; -1 where there is none (W = (2 * (stride // 2) +
        1)^2; all -1 for a pick that is no real candidate)."""
        offsets = _offsets(self.stride)
        out = np.full(picks.shape + (len(offsets),), -1, np.int64)
        for b, (cells, on, grid) in enumerate(zip(self.cells, self.on_lattice, self.grids)):
            real = (picks[b] >= 0) & (picks[b] < len(cells))
            out[b, real] = grid.find(cells[picks[b, real]][:, None, :] + offsets[None])
            off = real & ~on[np.clip(picks[b], 0, len(on) - 1)]
            out[b, off] = -1
            out[b, off, 0] = picks[b, off]  # a candidate off the lattice: its window is itself
        return out

    def spread(self, values: np.ndarray) -> np.ndarray:
        """(B, G) values of the scored candidates (a probability mass each) -> (B, G), each shared evenly by the
        candidates it stands for (the sum of a row is kept)."""
        out = np.zeros_like(values)
        for b in range(len(values)):
            counts = np.bincount(self.parent[b], minlength=values.shape[1])
            out[b] = values[b, self.parent[b]] / counts[self.parent[b]]
        return out


def _offsets(stride: int) -> np.ndarray:
    """(W, 2) int64 the cell offsets of a window, (0, 0) first, then by distance."""
    span = range(-(stride // 2), stride // 2 + 1)
    return np.array(sorted(((dx, dy) for dx in span for dy in span), key=lambda o: o[0] ** 2 + o[1] ** 2))


def coarse_lattice(
    cells: np.ndarray, mask: np.ndarray, stride: int, on_lattice: np.ndarray | None = None
) -> CoarseLattice:
    """cells (B, G, 2) int64 the lattice cells of B targets' candidates (:attr:`~densetnt_rt.goals.GoalBatch.cells`:
    a lattice whose cell (0, 0) neighbouring targets share, so they pick the same coarse cells), mask (B, G) bool
    (real candidates first), on_lattice (B, G) bool (None: all) -> their :class:`CoarseLattice`."""
    b_count, g = mask.shape
    offsets = _offsets(stride)
    scored = np.zeros((b_count, g), bool)
    parent = np.broadcast_to(np.arange(g), (b_count, g)).copy()
    rows, ons, grids = [], [], []
    for b in range(b_count):
        c = cells[b, : int(mask[b].sum())]
        on = np.ones(len(c), bool) if on_lattice is None else on_lattice[b, : len(c)]
        grid = CellIndex.of(c[on], np.flatnonzero(on))  # candidates off the lattice are in no cell
        rows.append(c)
        ons.append(on)
        grids.append(grid)
        on_sub = ((c % stride) == 0).all(axis=1) & on
        own = np.full(len(c), -1, np.int64)  # the nearest scored cell of each window
        for off in offsets[::-1]:  # nearest last, so it wins
            near = grid.find(c + off)
            hit = near >= 0
            hit[hit] = on_sub[near[hit]]
            own[hit] = near[hit]
        own[~on] = -1  # off the lattice: stands for itself
        scored[b, : len(c)] = on_sub | (own < 0)
        parent[b, : len(c)] = np.where(own >= 0, own, np.arange(len(c)))
    return CoarseLattice(stride, scored, parent, tuple(rows), tuple(ons), tuple(grids))
