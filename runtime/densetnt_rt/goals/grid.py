"""Integer-grid helpers for goal sampling: points near segments, inside polygons, inside disks."""

from __future__ import annotations

import numpy as np


def _disk_offsets(r: float) -> np.ndarray:
    """(W, 2) int64 integer offsets within radius ``r`` (in cells)."""
    n = int(np.ceil(r))
    o = np.stack(np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="ij"), -1).reshape(-1, 2)
    return o[(o * o).sum(1) <= r * r]


def grid_near_segments(a: np.ndarray, b: np.ndarray, reach_m: np.ndarray, spacing_m: float) -> np.ndarray:
    """Grid cells (multiples of ``spacing_m``) within ``reach_m`` of at least one segment a->b.

    a, b: (S, 2) float64 segment ends; reach_m: (S,) float64. Returns (N, 2) int64 cell indices, not unique.
    Each segment tests only the cells of a disk around its midpoint that can reach it.
    """
    if len(a) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    half = 0.5 * np.linalg.norm(b - a, axis=1)
    offsets = _disk_offsets((reach_m.max() + half.max()) / spacing_m + np.sqrt(0.5))
    centre = np.round(0.5 * (a + b) / spacing_m).astype(np.int64)  # (S, 2)
    cx = centre[:, 0:1] + offsets[None, :, 0]  # (S, W)
    cy = centre[:, 1:2] + offsets[None, :, 1]
    f32 = np.float32
    ax, ay = a[:, 0:1].astype(f32), a[:, 1:2].astype(f32)
    abx, aby = (b[:, 0:1] - a[:, 0:1]).astype(f32), (b[:, 1:2] - a[:, 1:2]).astype(f32)
    rx = cx.astype(f32) * f32(spacing_m) - ax
    ry = cy.astype(f32) * f32(spacing_m) - ay
    denom = np.maximum(abx * abx + aby * aby, f32(1e-12))
    t = np.clip((rx * abx + ry * aby) / denom, 0.0, 1.0)
    dx, dy = rx - t * abx, ry - t * aby
    near = dx * dx + dy * dy <= (reach_m.astype(f32) ** 2)[:, None]
    return np.stack([cx[near], cy[near]], 1)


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
    x, y = cells[:, 0], cells[:, 1]  # per-column reductions: axis-0 ones over (N, 2) are ~30x slower
    x0, y0 = x.min(), y.min()
    width = int(x.max() - x0 + 1)
    flat = (y - y0) * width + (x - x0)
    raster = np.zeros(width * int(y.max() - y0 + 1), dtype=bool)
    raster[flat] = True
    idx = np.flatnonzero(raster)
    return np.stack([idx % width + x0, idx // width + y0], 1)
