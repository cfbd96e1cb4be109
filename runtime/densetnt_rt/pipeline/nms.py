"""Non-maximum suppression of dense goal candidates, vectorised over many score rows at once."""

from __future__ import annotations

import numpy as np


def nms_goals(
    log_probs: np.ndarray,
    points: np.ndarray,
    mask: np.ndarray,
    n: int,
    radius_m: np.ndarray,
    score: str = "mass",
    with_ran_out: bool = False,
):
    """Select ``n`` goals per row: take the best, suppress candidates within ``radius_m`` of it, repeat.

    log_probs: (R, G) float log-probabilities; points: (R, G, 2) candidates, or (1, G, 2) shared by the rows;
    mask: (R, G) bool real candidates; radius_m: (R,) suppression radius per row.
    Returns idx (R, n) int64 indices of the selected goals and log_score (R, n) float64: with ``score="mass"``
    the log of the probability mass the pick suppresses (itself included), with ``"point"`` its own
    log-probability. When every real candidate is suppressed, the best unselected one is still taken (scored by
    its own probability); a row with fewer than ``n`` real candidates gets log_score -inf for the missing picks.
    ``with_ran_out``: also return ran_out (R,) bool, the rows that took such a suppressed candidate.
    """
    r, g = log_probs.shape
    lp = np.where(mask, log_probs.astype(np.float64), -np.inf)
    prob = np.exp(lp) if score == "mass" else None
    x = np.ascontiguousarray(points[..., 0], dtype=np.float32)  # (R or 1, G): float32 is exact to ~1 mm at 1e4 m
    y = np.ascontiguousarray(points[..., 1], dtype=np.float32)
    x_rows, y_rows = np.broadcast_to(x, (r, g)), np.broadcast_to(y, (r, g))
    r2 = (np.asarray(radius_m, dtype=np.float64) ** 2).astype(np.float32)[:, None]  # (R, 1)
    # key: lp where free, -inf where suppressed, selected or padding; left (lp itself, no longer needed whole): lp
    # until selected, the fallback. A separate array, not lp plus a large negative constant: lp + 1e30 is 1e30 for
    # every lp in float64, which would order the fallback picks by index instead of by probability.
    key, left = lp.copy(), lp
    idx = np.zeros((r, n), dtype=np.int64)
    out = np.full((r, n), -np.inf)
    rows = np.arange(r)
    near = np.empty((r, g), dtype=bool)
    newly = np.empty((r, g), dtype=bool)
    d2 = np.empty((r, g), dtype=np.float32)
    tmp = np.empty((r, g), dtype=np.float32)
    ran_out = np.zeros(r, dtype=bool)
    for k in range(n):
        pick = np.argmax(key, axis=1)
        spent = key[rows, pick] == -np.inf  # every real candidate suppressed: the best one not yet selected
        if spent.any():
            pick[spent] = np.argmax(left[spent], axis=1)
        ok = left[rows, pick] > -np.inf
        ran_out |= spent & ok
        idx[:, k] = pick
        np.subtract(x, x_rows[rows, pick][:, None], out=d2)
        np.square(d2, out=d2)
        np.subtract(y, y_rows[rows, pick][:, None], out=tmp)
        np.square(tmp, out=tmp)
        np.add(d2, tmp, out=d2)
        np.less_equal(d2, r2, out=near)
        if prob is not None:  # score == "mass"
            np.greater(key, -np.inf, out=newly)
            np.logical_and(newly, near, out=newly)  # free and suppressed by this pick: it absorbs their mass
            newly[rows, pick] = True
            mass = np.sum(prob, axis=1, where=newly)
            out[:, k] = np.where(ok, np.log(np.maximum(mass, 1e-300)), -np.inf)
        else:
            out[:, k] = np.where(ok, left[rows, pick], -np.inf)
        np.copyto(key, -np.inf, where=near)
        key[rows, pick] = -np.inf
        left[rows, pick] = -np.inf
    return (idx, out, ran_out) if with_ran_out else (idx, out)


def negligible_margin_nats(num_candidates: int) -> float:
    """Candidates more than this many nats below a row's best hold, all together, less than e^-16 (1e-7) of the
    best one's probability, so dropping them changes no mass score by more than that."""
    return float(np.log(max(num_candidates, 1)) + 16.0)


def keep_relevant(log_probs: np.ndarray, mask: np.ndarray, n: int, min_keep: int = 256) -> np.ndarray | None:
    """(R, T) int64 indices of the T best candidates of every row, T the largest count of candidates within
    :func:`negligible_margin_nats` of their row's best (at least ``min_keep`` and ``n``); None when that is
    every candidate. NMS on those T gives the picks of NMS on all G whenever a row still has a free
    candidate among them, and every suppressed mass within 1.2e-7 of the row's best probability; a row that
    ran out of free candidates among its T (``nms_goals(..., with_ran_out=True)``) must be redone on all G."""
    r, g = log_probs.shape
    lp = np.where(mask, log_probs, -np.inf)
    best = lp.max(axis=1, keepdims=True)
    within = (lp >= best - negligible_margin_nats(g)).sum(axis=1)
    t = int(min(g, max(within.max(initial=0), min_keep, n)))
    if t >= g:
        return None
    return np.argpartition(-lp, t - 1, axis=1)[:, :t]


def refine_goals(
    log_probs: np.ndarray, points: np.ndarray, mask: np.ndarray, idx: np.ndarray, radius_m: float
) -> np.ndarray:
    """(B, M, n, 2) float64 sub-grid goal positions: the probability-weighted mean of the candidates within
    ``radius_m`` of each selected goal (itself included), so that a peak lying between grid points is not
    rounded to one of them.

    log_probs: (B, M, G) score rows of B targets; points: (B, G, 2) the targets' candidates (shared by their M
    rows) and mask (B, G) or (B, M, G) bool their real candidates (per row); idx: (B, M, n) int64 selected
    candidates. A pick that is not a real
    candidate (the padding picks of a row with fewer than n) keeps its own position.
    """
    b_count, m, g = log_probs.shape
    out = np.empty(idx.shape + (2,))
    r2 = np.float32(radius_m**2)
    rows = np.arange(m)
    dx, dy, w = (np.empty((m, g), dtype=np.float32) for _ in range(3))
    for b in range(b_count):
        lp = np.where(mask[b], log_probs[b], -np.inf)  # (M, G)
        best = lp.max(axis=1, keepdims=True)
        prob = np.exp(lp - np.where(np.isfinite(best), best, 0.0)).astype(np.float32)  # 0 at padding
        x = points[b, :, 0].astype(np.float32)  # (G,), shared by the M rows
        y = points[b, :, 1].astype(np.float32)
        for k in range(idx.shape[2]):
            pick = idx[b, :, k]  # (M,)
            px, py = x[pick][:, None], y[pick][:, None]
            np.subtract(x, px, out=dx)
            np.subtract(y, py, out=dy)
            np.multiply(prob, dx * dx + dy * dy <= r2, out=w)
            total = w.sum(axis=1)
            real = prob[rows, pick] > 0
            inv = np.where(real & (total > 0), 1.0 / np.maximum(total, 1e-30), 0.0)
            out[b, :, k, 0] = px[:, 0] + (w * dx).sum(axis=1) * inv
            out[b, :, k, 1] = py[:, 0] + (w * dy).sum(axis=1) * inv
    return out
