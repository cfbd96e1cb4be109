"""Vectorised resampling of many polylines at once, restricted to regions of interest, and cutting them into
fixed-size segments.

Resampled points are anchored at each polyline's start: point k of a polyline of length L with n points lies at
arc length k * L / (n - 1) whether or not the rest of the polyline is kept, and segment c holds points
c * (Q - 1) .. c * (Q - 1) + Q - 1. Restricting to regions therefore never moves a point or a segment boundary;
it only skips the ones far away (and bounds the memory a huge or far-away polyline can take).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def _stack(polylines: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Every vertex in one (V, 2) float64 array, and the (N,) int64 vertex count of each polyline."""
    counts = np.array([len(p) for p in polylines], dtype=np.int64)
    return np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in polylines]), counts


def _arc_lengths(pts: np.ndarray, counts: np.ndarray):
    """For vertices ``pts`` (V, 2) of polylines with ``counts`` (N,): owner (V,) int64, same (V - 1,) bool (vertex
    i and i + 1 belong to one polyline), step (V,) float64 length of the edge ending at each vertex (0 at a
    polyline's first), s_local (V,) arc length from the polyline's start, and length (N,)."""
    owner = np.repeat(np.arange(len(counts)), counts)
    same = owner[1:] == owner[:-1]
    dx, dy = np.diff(pts[:, 0]), np.diff(pts[:, 1])  # columns: a norm over a last axis of 2 is ~5x slower
    step = np.zeros(len(pts))
    step[1:] = np.where(same, np.sqrt(dx * dx + dy * dy), 0.0)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    s_cum = np.cumsum(step)
    s_local = s_cum - s_cum[first][owner]
    length = s_local[np.cumsum(counts) - 1]
    return owner, same, step, s_local, length


LONG_SEGMENT_M = 50.0  # segments longer than this are clipped exactly against the boxes


def _clip(a: np.ndarray, b: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Liang-Barsky clipping of segment i, a[i] -> b[i] ((E, 2)), against boxes[i] ((E, 4) xmin, ymin, xmax,
    ymax). Returns ok (E,) bool and the parameter interval t0, t1 (E,) inside the box."""
    d = b - a
    lo, hi = boxes[:, :2] - a, boxes[:, 2:] - a
    with np.errstate(divide="ignore", invalid="ignore"):
        ta, tb = lo / d, hi / d
    t_enter = np.where(d == 0, np.where(lo <= 0, -np.inf, np.inf), np.minimum(ta, tb))
    t_exit = np.where(d == 0, np.where(hi >= 0, np.inf, -np.inf), np.maximum(ta, tb))
    t0 = np.maximum(t_enter.max(-1), 0.0)
    t1 = np.minimum(t_exit.min(-1), 1.0)
    return t0 <= t1, t0, t1


def _segment_box_pairs(a: np.ndarray, b: np.ndarray, seg_len_m: np.ndarray, boxes: np.ndarray):
    """Segments a[i] -> b[i] ((E, 2), lengths ``seg_len_m`` (E,)) touching a box: (segment index, t0, t1) per
    (segment, box) pair; short segments are taken whole when their bounding box overlaps, long ones are clipped
    exactly."""
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    overlap = (
        (lo[:, None, 0] <= boxes[None, :, 2])
        & (hi[:, None, 0] >= boxes[None, :, 0])
        & (lo[:, None, 1] <= boxes[None, :, 3])
        & (hi[:, None, 1] >= boxes[None, :, 1])
    )
    long = seg_len_m > LONG_SEGMENT_M
    short = np.flatnonzero(~long & overlap.any(1))  # taken whole: one range per segment
    seg, box = np.nonzero(overlap & long[:, None])  # clipped exactly against each box
    ok, t0, t1 = _clip(a[seg], b[seg], boxes[box])
    seg, t0, t1 = seg[ok], t0[ok], t1[ok]
    return (
        np.concatenate([short, seg]),
        np.concatenate([np.zeros(len(short)), t0]),
        np.concatenate([np.ones(len(short)), t1]),
    )


def _merge_ranges(own: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge overlapping or touching integer ranges [lo, hi] of the same owner."""
    big = int(hi.max()) + 2
    order = np.argsort(own * big + lo, kind="stable")  # by (own, lo): one key sorts ~2x faster than lexsort
    own, lo, hi = own[order], lo[order], hi[order]
    run_max = np.maximum.accumulate(own * big + hi)
    start = np.ones(len(own), bool)
    start[1:] = own[1:] * big + lo[1:] > run_max[:-1] + 1
    group = np.cumsum(start) - 1
    m_hi = np.zeros(group[-1] + 1, np.int64)
    np.maximum.at(m_hi, group, hi)
    return own[start], lo[start], m_hi


def resample_polylines(
    polylines: Sequence[np.ndarray], spacing_m: float, boxes: np.ndarray | None = None, chunk: int = 1
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Resample every polyline to evenly spaced points about ``spacing_m`` apart (end points kept).

    polylines: sequence of (P_i, 2) arrays, P_i >= 1. A polyline of length L gets ``max(1, round(L / spacing)) + 1``
    points (a zero-length one gets 2 identical points). With ``boxes`` ((R, 4) xmin, ymin, xmax, ymax), only the
    points of the ``chunk``-point-aligned runs [c * chunk, (c + 1) * chunk] that touch a box are produced.
    Returns points (M, 2) float64, owner (M,) int64 polyline index, and k (M,) int64 the point's index along its
    polyline; sorted by (owner, k).
    """
    empty = np.zeros((0, 2)), np.zeros((0,), np.int64), np.zeros((0,), np.int64)
    if len(polylines) == 0:
        return empty
    pts, counts = _stack(polylines)
    index = np.arange(len(counts))  # input index of each polyline kept
    if boxes is not None:
        boxes = np.asarray(boxes, float)
        near = _near_boxes(pts, counts, boxes)  # the rest cannot touch a box
        if not near.any():
            return empty
        if not near.all():
            pts, counts, index = pts[np.repeat(near, counts)], counts[near], index[near]
    vowner, same, vstep, s_local, length = _arc_lengths(pts, counts)
    n_out = np.maximum(1, np.round(length / spacing_m).astype(np.int64)) + 1
    step = length / (n_out - 1)  # (N,) actual spacing
    if boxes is None:
        owner = np.repeat(np.arange(len(counts)), n_out)
        k = np.arange(len(owner)) - np.repeat(np.cumsum(n_out) - n_out, n_out)
    else:
        owner, k = _ranges_in_boxes(pts, counts, vowner, same, vstep, s_local, step, n_out, boxes, chunk)
        if len(owner) == 0:
            return empty
    # global arc length: polylines laid end to end with a 1 m gap so np.interp never mixes two of them
    offset = np.concatenate([[0.0], np.cumsum(length + 1.0)[:-1]])
    xp = s_local + offset[vowner]
    s = offset[owner] + np.minimum(k * step[owner], length[owner])
    out = np.stack([np.interp(s, xp, pts[:, 0]), np.interp(s, xp, pts[:, 1])], axis=1)
    return out, index[owner], k


def _near_boxes(pts: np.ndarray, counts: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(N,) bool: the polylines (vertices ``pts`` (V, 2), ``counts`` (N,)) whose bounding box overlaps one of
    ``boxes`` ((R, 4)); a cheap first cut, so that the far side of a large map never reaches the arc-length and
    clipping passes."""
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    x, y = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])  # 1-D reductions: faster than axis 0
    lo_x, hi_x = np.minimum.reduceat(x, first), np.maximum.reduceat(x, first)
    lo_y, hi_y = np.minimum.reduceat(y, first), np.maximum.reduceat(y, first)
    overlap = (
        (lo_x[:, None] <= boxes[None, :, 2])
        & (hi_x[:, None] >= boxes[None, :, 0])
        & (lo_y[:, None] <= boxes[None, :, 3])
        & (hi_y[:, None] >= boxes[None, :, 1])
    )
    return np.asarray(overlap.any(1))


def _ranges_in_boxes(pts, counts, vowner, same, vstep, s_local, step, n_out, boxes, chunk):
    """(owner, k) of the resampled points in chunk-aligned runs touching the boxes, unique and sorted.

    pts (V, 2), counts (N,), vowner, same, vstep, s_local: as from :func:`_arc_lengths`; step (N,) resampled
    spacing and n_out (N,) resampled point count of each polyline."""
    j = np.flatnonzero(same)  # segment: vertex j -> j + 1 of one polyline
    j_end = j + 1
    seg_len = vstep[j_end]
    single = np.flatnonzero(counts == 1)  # polylines of one vertex: a zero-length segment
    if len(single):
        first = (np.cumsum(counts) - counts)[single]
        j, j_end = np.concatenate([j, first]), np.concatenate([j_end, first])
        seg_len = np.concatenate([seg_len, np.zeros(len(first))])
    seg, t0, t1 = _segment_box_pairs(pts[j], pts[j_end], seg_len, boxes)
    if len(seg) == 0:
        return np.zeros((0,), np.int64), np.zeros((0,), np.int64)
    js, je = j[seg], j_end[seg]
    own = vowner[js]
    seg_len = s_local[je] - s_local[js]
    st = np.maximum(step[own], 1e-12)
    k_lo = np.floor((s_local[js] + t0 * seg_len) / st + 1e-9).astype(np.int64)
    k_hi = np.ceil((s_local[js] + t1 * seg_len) / st - 1e-9).astype(np.int64)
    k_lo = np.maximum((k_lo // chunk) * chunk, 0)
    k_hi = np.minimum(-(-k_hi // chunk) * chunk, n_out[own] - 1)
    k_lo = np.minimum(k_lo, k_hi)
    own, k_lo, k_hi = _merge_ranges(own, k_lo, k_hi)
    count = k_hi - k_lo + 1
    owner = np.repeat(own, count)
    k = np.repeat(k_lo, count) + np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    return owner, k


def cut_segments(
    owner: np.ndarray, k: np.ndarray, points_per_segment: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cut resampled polylines into segments of ``points_per_segment`` points sharing their end points.

    owner, k: (M,) int64 polyline index and point index of each resampled point (sorted by (owner, k)); segment
    c of a polyline holds its points k = c * (Q - 1) .. c * (Q - 1) + Q - 1 that exist.
    Returns index (S, Q) int64 into the points (padding repeats the segment's last point),
    point_mask (S, Q) bool, and segment_owner (S,) int64.
    """
    q = points_per_segment
    if len(owner) == 0:
        z = np.zeros((0, q), dtype=np.int64)
        return z, z.astype(bool), np.zeros((0,), dtype=np.int64)
    step = q - 1
    seg = k // step
    # a point with k % step == 0 (k > 0) also ends the previous segment
    shared = (k % step == 0) & (k > 0)
    m_idx = np.concatenate([np.arange(len(k)), np.flatnonzero(shared)])
    m_seg = np.concatenate([seg, seg[shared] - 1])
    m_pos = np.concatenate([k - seg * step, np.full(shared.sum(), step)])
    m_own = owner[m_idx]
    key = m_own * (int(seg.max()) + 2) + m_seg
    uniq, inverse = np.unique(key, return_inverse=True)
    idx = np.full((len(uniq), q), -1, dtype=np.int64)
    idx[inverse, m_pos] = m_idx
    mask = idx >= 0
    # pad with the last real point of the segment (segments always have a point at their start or end)
    last = np.where(mask, idx, -1).max(1)
    first = np.where(mask, idx, np.iinfo(np.int64).max).min(1)
    idx = np.where(mask, idx, np.maximum(last, 0)[:, None])
    idx = np.where(idx < 0, first[:, None], idx)
    seg_owner = uniq // (int(seg.max()) + 2)
    return idx, mask, seg_owner
