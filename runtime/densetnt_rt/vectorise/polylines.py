"""Vectorised resampling of many polylines at once and cutting them into fixed-size segments."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def resample_polylines(polylines: Sequence[np.ndarray], spacing_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Resample every polyline to evenly spaced points about ``spacing_m`` apart (end points kept).

    polylines: sequence of (P_i, 2) arrays, P_i >= 1.
    Returns points (M, 2) float64 and owner (M,) int64, the index of the polyline of each point; the points
    of one polyline are contiguous and in order. A polyline of length L gets ``max(1, round(L / spacing)) + 1``
    points (a zero-length one gets 2 identical points).
    """
    if len(polylines) == 0:
        return np.zeros((0, 2)), np.zeros((0,), dtype=np.int64)
    counts = np.array([len(p) for p in polylines])
    pts = np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in polylines])
    owner_in = np.repeat(np.arange(len(polylines)), counts)
    step = np.zeros(len(pts))
    same = owner_in[1:] == owner_in[:-1]
    step[1:] = np.where(same, np.linalg.norm(np.diff(pts, axis=0), axis=1), 0.0)
    s_cum = np.cumsum(step)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    start_s = s_cum[first]
    length = s_cum[np.cumsum(counts) - 1] - start_s  # (N,)
    n_out = np.maximum(1, np.round(length / spacing_m).astype(np.int64)) + 1
    # global arc length: polylines laid end to end with a gap of 1 m so np.interp never mixes two of them
    offset = np.concatenate([[0.0], np.cumsum(length + 1.0)[:-1]])
    xp = s_cum - start_s[owner_in] + offset[owner_in]
    owner = np.repeat(np.arange(len(polylines)), n_out)
    local_idx = np.arange(len(owner)) - np.repeat(np.cumsum(n_out) - n_out, n_out)
    frac = local_idx / (n_out[owner] - 1)
    s = offset[owner] + frac * length[owner]
    out = np.stack([np.interp(s, xp, pts[:, 0]), np.interp(s, xp, pts[:, 1])], axis=1)
    return out, owner


def cut_segments(owner: np.ndarray, points_per_segment: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cut contiguous polylines into segments of ``points_per_segment`` points sharing their end points.

    owner: (M,) int64 polyline index of each resampled point (contiguous runs, as from resample_polylines).
    Returns index (S, points_per_segment) int64 into the points (padding repeats the last point),
    point_mask (S, points_per_segment) bool, and segment_owner (S,) int64.
    A run of n points gives ``ceil((n - 1) / (points_per_segment - 1))`` segments (at least 1).
    """
    if len(owner) == 0:
        z = np.zeros((0, points_per_segment), dtype=np.int64)
        return z, z.astype(bool), np.zeros((0,), dtype=np.int64)
    step = points_per_segment - 1
    starts = np.flatnonzero(np.concatenate([[True], owner[1:] != owner[:-1]]))
    n = np.diff(np.concatenate([starts, [len(owner)]]))
    n_seg = np.maximum(1, -(-(n - 1) // step))
    seg_run = np.repeat(np.arange(len(starts)), n_seg)
    k = np.arange(len(seg_run)) - np.repeat(np.cumsum(n_seg) - n_seg, n_seg)
    first = starts[seg_run] + k * step
    last = starts[seg_run] + n[seg_run] - 1
    idx = first[:, None] + np.arange(points_per_segment)[None, :]
    mask = idx <= last[:, None]
    idx = np.minimum(idx, last[:, None])
    return idx, mask, owner[starts[seg_run]]
