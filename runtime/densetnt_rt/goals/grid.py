"""Integer-grid helpers for goal sampling: points near segments, inside polygons, inside disks."""

from __future__ import annotations

import numpy as np


def grid_near_segments(a: np.ndarray, b: np.ndarray, reach_m: np.ndarray, spacing_m: float) -> np.ndarray:
    """Grid cells (multiples of ``spacing_m``) within ``reach_m`` of at least one segment a->b.

    a, b: (S, 2) float64 segment ends; reach_m: (S,) float64. Returns (N, 2) int64 cell indices, not unique.
    """
    if len(a) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    half = 0.5 * np.linalg.norm(b - a, axis=1)
    r = int(np.ceil((reach_m.max() + half.max()) / spacing_m)) + 1
    offsets = np.stack(np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1), indexing="ij"), -1).reshape(-1, 2)
    centre = np.round(0.5 * (a + b) / spacing_m).astype(np.int64)  # (S, 2)
    cells = centre[:, None, :] + offsets[None, :, :]  # (S, W, 2)
    p = cells * spacing_m
    ab = b - a
    denom = np.maximum((ab * ab).sum(1), 1e-12)
    t = np.clip(((p - a[:, None]) * ab[:, None]).sum(-1) / denom[:, None], 0.0, 1.0)
    d = p - (a[:, None] + t[..., None] * ab[:, None])
    near = (d * d).sum(-1) <= (reach_m**2)[:, None]
    return cells[near]


def grid_in_polygon(polygon: np.ndarray, spacing_m: float) -> np.ndarray:
    """(N, 2) int64 grid cells inside ``polygon`` ((E, 2) float64, not closed), even-odd rule."""
    lo = np.floor(polygon.min(0) / spacing_m).astype(np.int64)
    hi = np.ceil(polygon.max(0) / spacing_m).astype(np.int64)
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1), indexing="ij")
    cells = np.stack([gx.ravel(), gy.ravel()], 1)
    p = cells * spacing_m
    x0, y0 = polygon[:, 0], polygon[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    py = p[:, 1:2]
    crosses = (y0 > py) != (y1 > py)  # (N, E)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
    inside = (crosses & (p[:, 0:1] < x_at)).sum(1) % 2 == 1
    return cells[inside]


def grid_in_disk(center: np.ndarray, radius_m: float, spacing_m: float) -> np.ndarray:
    """(N, 2) int64 grid cells within ``radius_m`` of ``center`` ((2,) float64)."""
    return grid_near_segments(center[None], center[None], np.array([radius_m]), spacing_m)


def unique_cells(cells: np.ndarray) -> np.ndarray:
    """Deduplicate (N, 2) int64 cells; sorted by (y, x) so the order is deterministic."""
    if len(cells) == 0:
        return cells.reshape(0, 2)
    order = np.lexsort((cells[:, 0], cells[:, 1]))
    c = cells[order]
    keep = np.concatenate([[True], (np.diff(c, axis=0) != 0).any(1)])
    return c[keep]
