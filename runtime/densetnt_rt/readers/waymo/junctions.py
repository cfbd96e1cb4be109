"""Which lanes lie inside a junction, derived from geometry (Waymo maps have no such flag).

A lane counts as in a junction when its centreline crosses the centreline of another lane away from both
lanes' ends. Lanes through a junction cross each other (left turns cross oncoming traffic, straight lanes
cross the cross street); lanes along a road meet only end to end, at forks and merges, and neighbours run
side by side. Waymo attaches traffic signals to the lanes inside the junction, and this rule marks 10 of the
12 signal-controlled lanes of scenario 637f20cafde22ff8 (the other two are right turns, which cross
nothing). Waymo's ``interpolating`` flag is no substitute: it is unset on every lane of that scenario.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final

import numpy as np

STRIDE: Final = 4  # keep every 4th centreline point (Waymo samples lanes every 0.5 m)
CELL_M: Final = 8.0  # grid cell for candidate pairs; longer segments are split to fit
END_MARGIN_M: Final = 0.5  # crossings this close to a lane's first or last point are joins, not crossings


def _segments(centerlines: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Decimated segments of all lanes: starts (S, 2), ends (S, 2) float64 and lane index (S,) int64."""
    counts = np.array([len(c) for c in centerlines], dtype=np.int64)
    pts = np.concatenate(centerlines)  # (N, 2)
    lane = np.repeat(np.arange(len(counts)), counts)
    pos = np.arange(len(pts)) - np.repeat(np.cumsum(counts) - counts, counts)  # index within its lane
    keep = (pos % STRIDE == 0) | (pos == counts[lane] - 1)
    pts, lane = pts[keep], lane[keep]
    same = lane[:-1] == lane[1:]
    a, b, lane = pts[:-1][same], pts[1:][same], lane[:-1][same]
    pieces = np.maximum(1, np.ceil(np.linalg.norm(b - a, axis=1) / CELL_M)).astype(np.int64)
    if (pieces > 1).any():  # split long segments so that each touches at most 2 x 2 cells
        seg = np.repeat(np.arange(len(a)), pieces)
        k = np.arange(len(seg)) - np.repeat(np.cumsum(pieces) - pieces, pieces)
        f0 = (k / pieces[seg])[:, None]
        f1 = ((k + 1) / pieces[seg])[:, None]
        d = b[seg] - a[seg]
        a, b, lane = a[seg] + f0 * d, a[seg] + f1 * d, lane[seg]
    return a, b, lane


def _candidates(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segment index pairs (i, j) that share a grid cell: each (N,) int64, duplicates possible."""
    lo = np.floor(np.minimum(a, b) / CELL_M).astype(np.int64)
    hi = np.floor(np.maximum(a, b) / CELL_M).astype(np.int64)
    origin = lo.min(axis=0)
    rows = (hi - origin)[:, 1].max() + 1
    seg = np.arange(len(a), dtype=np.int64)
    keys = []
    for cx, cy in ((lo[:, 0], lo[:, 1]), (hi[:, 0], lo[:, 1]), (lo[:, 0], hi[:, 1]), (hi[:, 0], hi[:, 1])):
        keys.append(((cx - origin[0]) * rows + (cy - origin[1])) * len(a) + seg)
    entries = np.unique(np.concatenate(keys))  # sorted by cell, then segment
    cell, seg = entries // len(a), entries % len(a)
    first, second = [], []
    k = 1
    while k < len(cell):
        same = cell[:-k] == cell[k:]
        if not same.any():
            break
        first.append(seg[:-k][same])
        second.append(seg[k:][same])
        k += 1
    if not first:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(first), np.concatenate(second)


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def crossing_lanes(centerlines: Sequence[np.ndarray]) -> np.ndarray:
    """(L,) bool: lane ``l`` crosses another lane. ``centerlines[l]`` is (P, 2) float64 with P >= 2."""
    out = np.zeros(len(centerlines), dtype=bool)
    if len(centerlines) < 2:
        return out
    a, b, lane = _segments(centerlines)
    i, j = _candidates(a, b)
    other = lane[i] != lane[j]
    i, j = i[other], j[other]
    r, s, q = b[i] - a[i], b[j] - a[j], a[j] - a[i]
    den = _cross(r, s)
    ok = np.abs(den) > 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ok, _cross(q, s) / den, -1.0)
        u = np.where(ok, _cross(q, r) / den, -1.0)
    hit = (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)  # ends of lanes are excluded by END_MARGIN_M below
    i, j, point = i[hit], j[hit], a[i[hit]] + t[hit, None] * r[hit]
    firsts = np.array([c[0] for c in centerlines])  # (L, 2)
    lasts = np.array([c[-1] for c in centerlines])
    margin = np.ones(len(i), dtype=bool)
    for seg in (i, j):
        for ends in (firsts, lasts):
            margin &= np.linalg.norm(point - ends[lane[seg]], axis=1) > END_MARGIN_M
    out[lane[i[margin]]] = True
    out[lane[j[margin]]] = True
    return out
