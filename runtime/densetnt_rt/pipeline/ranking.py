"""Ranking the N^3 goal sets of the three stages by joint probability, with optional 8 s-goal suppression."""

from __future__ import annotations

import numpy as np


def joint_log_scores(s0: np.ndarray, s1: np.ndarray, s2: np.ndarray) -> np.ndarray:
    """Joint log-score of every goal set: log p(g3) + log p(g5 | g3) + log p(g8 | g3, g5).

    s0: (B, N), s1: (B, N, N) indexed [i, j], s2: (B, N, N, N) indexed [i, j, l]. Returns (B, N, N, N).
    """
    return s0[:, :, None, None] + s1[:, :, :, None] + s2


def top_k_sets(joint: np.ndarray, final_goals: np.ndarray, k: int, radius_m: np.ndarray, with_kept: bool = False):
    """Best ``k`` goal sets per target, skipping sets whose 8 s goal is within ``radius_m`` of a better kept set.

    joint: (B, Z) log-scores of Z flattened sets; final_goals: (B, Z, 2) their 8 s goals; radius_m: (B,) (0 turns
    suppression off). Returns flat set indices (B, k) int64 and their log-scores (B, k). When suppression
    leaves fewer than k sets, the best suppressed ones fill the rest, in score order; sets with -inf score come
    last. ``with_kept``: also return kept (B,) int64, the sets kept before any filling in (k when none was).
    """
    b_count, z = joint.shape
    order = np.argsort(-joint, axis=1, kind="stable")  # (B, Z), -inf last
    chosen = np.zeros((b_count, k), dtype=np.int64)
    kept = np.zeros(b_count, dtype=np.int64)
    for b in range(b_count):
        goals = final_goals[b, order[b]]
        r2 = float(radius_m[b]) ** 2
        keep: list[int] = []
        spare: list[int] = []  # suppressed or -inf positions, in score order
        for pos in range(z):
            if len(keep) == k:
                break
            if not np.isfinite(joint[b, order[b, pos]]):
                spare.append(pos)
                continue
            if keep and r2 > 0:
                d = goals[keep] - goals[pos]
                if ((d * d).sum(1) <= r2).any():
                    spare.append(pos)
                    continue
            keep.append(pos)
        kept[b] = len(keep)
        if len(keep) < k:
            rest = spare + [p for p in range(z) if p not in keep and p not in spare]
            keep = sorted(keep + rest[: k - len(keep)])
        chosen[b] = order[b, keep]
    scores = np.take_along_axis(joint, chosen, axis=1)
    return (chosen, scores, kept) if with_kept else (chosen, scores)


def mode_probabilities(log_scores: np.ndarray) -> np.ndarray:
    """(B, K) log-scores -> (B, K) probabilities normalised over the K kept modes (-inf -> 0)."""
    m = np.max(np.where(np.isfinite(log_scores), log_scores, -np.inf), axis=1, keepdims=True)
    m = np.where(np.isfinite(m), m, 0.0)
    e = np.where(np.isfinite(log_scores), np.exp(log_scores - m), 0.0)
    total = e.sum(1, keepdims=True)
    return np.where(total > 0, e / np.maximum(total, 1e-300), 1.0 / log_scores.shape[1])
