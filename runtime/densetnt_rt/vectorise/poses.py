"""Polyline poses and polyline frames.

Every polyline has a pose (x, y, heading): an agent's is its last observed position and heading, a map segment's
is the mean of its points and the direction from its first to its last point. A polyline's own frame puts the
origin at its position and its heading along +y, the convention of :class:`~densetnt_rt.vectorise.frame.
TargetFrame`, so a target's own frame is the target frame. Poses go to the graphs as (x, y, cos, sin).
"""

from __future__ import annotations

import numpy as np

from densetnt_rt.vectorise import features as F


def segment_poses(points: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """points (S, Q, 2) float64 in some frame, mask (S, Q) bool -> (S, 3) float64 (x, y, heading_rad) in that
    frame: the mean of the real points and the direction from the first to the last real point (0 rad for a
    segment of one point)."""
    m = mask.astype(np.float64)
    count = np.maximum(m.sum(1), 1.0)
    centre = (points * m[..., None]).sum(1) / count[:, None]
    idx = np.arange(points.shape[1])
    first = np.where(mask, idx, points.shape[1]).min(1).clip(0, points.shape[1] - 1)
    last = np.where(mask, idx, -1).max(1).clip(0)
    rows = np.arange(len(points))
    d = points[rows, last] - points[rows, first]
    heading = np.arctan2(d[:, 1], d[:, 0])
    return np.concatenate([centre, heading[:, None]], axis=1)


def pose_features(poses: np.ndarray) -> np.ndarray:
    """(..., 3) (x, y, heading_rad) -> (..., 4) float32 (x, y, cos, sin)."""
    h = poses[..., 2]
    return np.stack([poses[..., 0], poses[..., 1], np.cos(h), np.sin(h)], -1).astype(np.float32)


def to_polyline_frames(vectors: np.ndarray, vector_mask: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """(P, V, F) float32 vectors in one frame, (P, V) bool mask, (P, 3) poses in that frame -> the vectors with
    start, end and velocity in each polyline's own frame (padded vectors stay zero)."""
    out = vectors.copy()
    h = poses[:, 2]
    # R(pi/2 - h): the polyline's heading onto +y; rows (sin h, -cos h) and (cos h, sin h)
    s, c = np.sin(h)[:, None], np.cos(h)[:, None]
    for cols in (F.START, F.END):
        dx = vectors[..., cols.start] - poses[:, None, 0]
        dy = vectors[..., cols.start + 1] - poses[:, None, 1]
        out[..., cols.start] = s * dx - c * dy
        out[..., cols.start + 1] = c * dx + s * dy
    vx, vy = vectors[..., F.VEL.start], vectors[..., F.VEL.start + 1]
    out[..., F.VEL.start] = s * vx - c * vy
    out[..., F.VEL.start + 1] = c * vx + s * vy
    out[..., F.IS_TARGET] = 0.0  # a scene row holds every target: the flag would be ambiguous there
    out[~vector_mask] = 0.0
    return out
