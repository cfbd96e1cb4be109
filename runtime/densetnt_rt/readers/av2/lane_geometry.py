"""Polyline geometry for AV2 lane segments: batched arc-length resampling, centrelines and widths."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final

import numpy as np

# av2-api computes a missing centreline from boundaries resampled to 10 points (NUM_CENTERLINE_INTERP_PTS).
CENTERLINE_POINTS: Final = 10


def resample_by_arc_length(polylines: Sequence[np.ndarray], num_points: int) -> np.ndarray:
    """(B, num_points, 2) float64: each (P_i, 2) float64 polyline (P_i >= 2) at equal arc-length steps.

    Both ends are kept. Zero-length segments (repeated points) are skipped; a polyline whose points are
    all the same stays that point. All polylines are handled in one vectorised pass: each polyline's
    normalised arc length is offset by twice its index so one ``searchsorted`` finds every segment.
    """
    lengths = np.array([len(p) for p in polylines], dtype=np.int64)  # (B,)
    if (lengths < 2).any():
        raise ValueError("every polyline needs at least 2 points")
    pts = np.concatenate(polylines).astype(np.float64)  # (S, 2)
    start = np.cumsum(lengths) - lengths  # (B,) first point of each polyline
    last = start + lengths - 1  # (B,)
    owner = np.repeat(np.arange(len(lengths)), lengths)  # (S,)
    seg_m = np.linalg.norm(np.diff(pts, axis=0), axis=1)  # (S-1,)
    arc_m = np.concatenate([[0.0], np.cumsum(seg_m)])  # (S,) runs on across polylines...
    arc_m -= arc_m[start][owner]  # ... so measure each from its own first point
    total_m = arc_m[last][owner]
    frac = np.divide(arc_m, total_m, out=np.zeros_like(arc_m), where=total_m > 0)  # (S,) in [0, 1]
    key = 2.0 * owner + frac  # (S,) non-decreasing
    want = 2.0 * np.arange(len(lengths))[:, None] + np.linspace(0.0, 1.0, num_points)  # (B, n)
    j = np.searchsorted(key, want, side="right") - 1  # segment j -> j + 1 holds each wanted point
    j = np.clip(j, start[:, None], last[:, None] - 1)
    span = key[j + 1] - key[j]
    w = np.divide(want - key[j], span, out=np.zeros_like(want), where=span > 0)
    return pts[j] + w[..., None] * (pts[j + 1] - pts[j])


def boundary_centerlines_and_widths(
    lefts: Sequence[np.ndarray], rights: Sequence[np.ndarray], num_points: int = CENTERLINE_POINTS
) -> tuple[np.ndarray, np.ndarray]:
    """Centrelines (B, num_points, 2) float64 and widths (B,) float64 of B lanes from their boundaries.

    lefts[i], rights[i]: (P, 2) float64 boundaries of lane i in driving order. The centreline is the mean
    of the two boundaries resampled by arc length; the width is the median distance between them.
    """
    if not lefts:
        return np.zeros((0, num_points, 2)), np.zeros(0)
    both = resample_by_arc_length([*lefts, *rights], num_points)
    left, right = both[: len(lefts)], both[len(lefts) :]
    widths_m = np.median(np.linalg.norm(left - right, axis=2), axis=1)
    return 0.5 * (left + right), widths_m


def orientation_free_key(points: np.ndarray, decimals: int = 6) -> bytes:
    """Bytes equal for two polylines with the same points in either order (rounded to ``decimals``)."""
    a = np.round(np.asarray(points, dtype=np.float64), decimals) + 0.0  # + 0.0 turns -0.0 into 0.0
    return min(a.tobytes(), a[::-1].tobytes())
