"""Reachable candidates: each stage scores only the candidates its prefixes can reach in the stage's time.

A stage starting from the goals of the previous stage (the target itself for the 3 s stage) keeps the candidates
within ``reach_m + reach_speed_factor * v * dt_s + reach_accel_mps2 / 2 * dt_s^2`` of at least one of those start
points, v the larger of the target's current speed and the prefix's mean speed over its last interval
(:func:`interval_speed_mps`). The rest of the grid is never fed to the scorer (whose cost is linear in the candidate
count), and counts as zero probability. Each prefix's distribution then covers the candidates in its own disk
(:func:`reach_cut`, :func:`renormalise_rows`), so a prefix scores the same whichever prefixes share its call.

With ``reach_center: extrapolated`` the disk is centred where the start point's velocity carries it in ``dt``
(:func:`extrapolated_centres`) instead of on the start point, and a disk of ``reach_m`` around the start point joins
it; the same radius then covers a far smaller area ahead of a moving target (docs/decisions.md, "Reach disks ahead
of the target").
"""

from __future__ import annotations

import numpy as np

from densetnt_rt.goals import GoalBatch

REACH_CHUNK = 1 << 18  # start-candidate pairs per vectorised pass of in_disks() (per target)


def reach_radius_m(
    reach_m: float, speed_factor: float, speed_mps: np.ndarray, dt_s: float, accel_mps2: float = 0.0
) -> np.ndarray:
    """Radius of the reachable disk around each start point, ``reach_m + speed_factor * v * dt + accel_mps2 / 2 *
    dt^2``: (B, M) speeds -> (B, M) metres."""
    return reach_m + speed_factor * np.asarray(speed_mps, dtype=np.float64) * dt_s + 0.5 * accel_mps2 * dt_s**2


def interval_speed_mps(speed_mps: np.ndarray, start: np.ndarray | float, end: np.ndarray, dt_s: float) -> np.ndarray:
    """The v of the next stage's reach: the larger of the current speed ``speed_mps`` (broadcast) and the mean
    speed from ``start`` to ``end`` ((..., 2) points) over ``dt_s``. -> (...) float64 m/s."""
    return np.maximum(speed_mps, np.linalg.norm(np.asarray(end) - start, axis=-1) / dt_s)


def extrapolated_centres(starts: np.ndarray, velocity_mps: np.ndarray, dt_s: float) -> np.ndarray:
    """(B, M, 2) where each start point (B, M, 2) gets in ``dt_s`` at its velocity (B, M, 2) m/s."""
    return np.asarray(starts, dtype=np.float64) + np.asarray(velocity_mps, dtype=np.float64) * dt_s


def in_disks(points: np.ndarray, mask: np.ndarray, starts: np.ndarray, radius_m: np.ndarray) -> np.ndarray:
    """(B, M, G) bool: the real candidates (points (B, G, 2), mask (B, G)) within ``radius_m`` (B, M) of each
    start point (B, M, 2), computed in passes of REACH_CHUNK start-candidate pairs."""
    out = np.empty(starts.shape[:2] + mask.shape[1:], dtype=bool)
    r2 = (radius_m**2).astype(np.float32)  # (B, M)
    px, py = (np.ascontiguousarray(points[..., i], dtype=np.float32) for i in (0, 1))  # (B, G) each
    sx, sy = (starts[..., i].astype(np.float32) for i in (0, 1))  # (B, M) each
    step = max(1, REACH_CHUNK // max(1, points.shape[1]))  # start points per pass: (B, step, G) temporaries
    for m0 in range(0, starts.shape[1], step):
        m = slice(m0, m0 + step)
        dx = px[:, None, :] - sx[:, m, None]  # (B, step, G)
        dy = py[:, None, :] - sy[:, m, None]
        out[:, m] = dx * dx + dy * dy <= r2[:, m, None]
    return out & mask[:, None]


def _union(disks: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(B, G) the candidates in at least one of ``disks`` (B, M, G); a target with none keeps all of ``mask``."""
    keep = np.any(disks, axis=1)
    none = ~np.any(keep, axis=1)
    keep[none] = mask[none]
    return keep


def reachable(points: np.ndarray, mask: np.ndarray, starts: np.ndarray, radius_m: np.ndarray) -> np.ndarray:
    """(B, G) bool: real candidates within ``radius_m`` of at least one start point.

    points (B, G, 2) candidates; mask (B, G) real candidates; starts (B, M, 2); radius_m (B, M). A target none of
    whose candidates is in reach keeps them all (a start point off the grid must still get scored goals).
    """
    return _union(in_disks(points, mask, starts, radius_m), mask)


def reach_disks(
    points: np.ndarray,
    mask: np.ndarray,
    starts: np.ndarray,
    radius_m: np.ndarray,
    centres: np.ndarray | None = None,
    start_radius_m: float = 0.0,
) -> np.ndarray:
    """(B, M, G) bool: each row's reach over the candidates (points (B, G, 2), mask (B, G)): the disk of
    ``radius_m`` (B, M) around its start (B, M, 2), or with ``centres`` (B, M, 2) around its centre joined by
    the disk of ``start_radius_m`` around its start."""
    if centres is None:
        return in_disks(points, mask, starts, radius_m)
    ahead = in_disks(points, mask, centres, radius_m)
    return ahead | in_disks(points, mask, starts, np.full(np.shape(radius_m), start_radius_m))


def reach_cut(
    goals: GoalBatch,
    starts: np.ndarray,
    radius_m: np.ndarray,
    centres: np.ndarray | None = None,
    start_radius_m: float = 0.0,
) -> tuple[GoalBatch, np.ndarray, np.ndarray]:
    """The candidates a stage scores and each of its rows' own: the union of the disks (:func:`reachable`) packed
    to the front (:func:`compact`: a (B, G') batch and its (B, G') indices into the grid), and rows (B, M, G')
    bool, each start's own disk within it. A row with none in its disk keeps every scored candidate, as a target
    with none keeps its grid (only the 3 s stage's one row can: a later start is a goal of the stage before,
    within ``refine_radius_m`` < ``reach_m`` of a candidate, so its own disk is never empty and its row never
    depends on the other rows of its call). ``centres`` (B, M, 2): each row's disk of ``radius_m`` around its
    centre instead of its start, joined by the disk of ``start_radius_m`` (``reach_m``) around the start, which
    keeps that guarantee."""
    disks = reach_disks(goals.points, goals.mask, starts, radius_m, centres, start_radius_m)  # (B, M, G)
    sub, index = compact(goals, _union(disks, goals.mask))
    rows = np.take_along_axis(disks, index[:, None, :], axis=2) & sub.mask[:, None]  # (B, M, G')
    none = ~rows.any(axis=2)
    rows[none] = np.broadcast_to(sub.mask[:, None], rows.shape)[none]
    return sub, index, rows


def renormalise_rows(log_probs: np.ndarray, rows: np.ndarray, fill: float) -> np.ndarray:
    """(B, M, G) log-probabilities normalised over each row's own candidates ``rows`` (B, M, G) bool, ``fill``
    elsewhere: a log-softmax over all G restricted to a subset is the same log-softmax over that subset alone."""
    lp = np.where(rows, log_probs.astype(np.float64), -np.inf)
    top = lp.max(axis=2, keepdims=True)
    top = np.where(np.isfinite(top), top, 0.0)
    lse = top + np.log(np.maximum(np.exp(lp - top).sum(axis=2, keepdims=True), 1e-300))
    return np.where(rows, lp - lse, fill).astype(np.float32)


def compact(goals: GoalBatch, keep: np.ndarray) -> tuple[GoalBatch, np.ndarray]:
    """The kept candidates of every target packed to the front: a (B, G') batch and its (B, G') int64 indices
    into the full (B, G) grid (padding rows point at index 0 and are masked)."""
    bi, gi = np.nonzero(keep)  # kept candidates, target by target in grid order
    counts = np.bincount(bi, minlength=len(keep))
    g = max(1, int(counts.max(initial=0)))
    rank = np.arange(len(bi)) - np.repeat(np.cumsum(counts) - counts, counts)  # each one's place in its row
    sub_mask = np.arange(g)[None, :] < counts[:, None]
    index = np.zeros((len(keep), g), np.int64)
    index[bi, rank] = gi
    points = np.zeros((len(keep), g, 2), np.float32)
    points[bi, rank] = goals.points[bi, gi]
    return GoalBatch(points, sub_mask, goals.fallback), index


def scatter(
    sub_log_probs: np.ndarray, index: np.ndarray, sub_mask: np.ndarray, num_goals: int, fill: float
) -> np.ndarray:
    """(B, M, G') log-probabilities of the compacted candidates -> (B, M, G) on the full grid, ``fill`` elsewhere."""
    b, m, _ = sub_log_probs.shape
    out = np.full((b, m, num_goals), fill, dtype=sub_log_probs.dtype)
    bi, gi = np.nonzero(sub_mask)
    out[bi, :, index[bi, gi]] = sub_log_probs[bi, :, gi]
    return out
