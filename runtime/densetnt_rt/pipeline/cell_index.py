"""A dense index of integer lattice cells: which entry sits at a cell, found by array indexing instead of a
search (the coarse sub-lattice's windows, the shared context's tiles)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CellIndex:
    """origin (2,) int64 the cell at index [0, 0]; index (X, Y) int64 the value at each cell, -1 where none."""

    origin: np.ndarray
    index: np.ndarray

    @staticmethod
    def of(cells: np.ndarray, values: np.ndarray) -> CellIndex:
        """(N, 2) int64 distinct cells and their (N,) int64 values (>= 0) -> the index over their bounding box."""
        lo = cells.min(axis=0) if len(cells) else np.zeros(2, np.int64)
        hi = cells.max(axis=0) if len(cells) else np.zeros(2, np.int64)
        index = np.full(tuple(hi - lo + 1), -1, np.int64)
        index[cells[:, 0] - lo[0], cells[:, 1] - lo[1]] = values
        return CellIndex(lo, index)

    def find(self, queries: np.ndarray) -> np.ndarray:
        """(..., 2) int64 cells -> (...) int64 their values, -1 for a cell with none (or outside the box)."""
        q = queries - self.origin
        inside = ((q >= 0) & (q < np.array(self.index.shape))).all(-1)
        out = np.full(q.shape[:-1], -1, np.int64)
        out[inside] = self.index[q[inside][:, 0], q[inside][:, 1]]
        return out
