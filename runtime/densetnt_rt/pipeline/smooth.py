"""Smooth completion: the completer's K trajectories projected onto low-degree polynomials in time that start
at the target and pass (in the least-squares sense, weighted) through their goal set.

The completer regresses each of the T points on its own, so its outputs wobble from step to step (median RMS
jerk of ~400 m/s^3 on real Waymo scenes, against ~40 for the recorded tracks); the goal sets are what the model
scores and ranks. A polynomial of degree D without a constant term (so p(0) = the current position) fitted to
the T points and, with ``goal_weight``, to the three goals removes the wobble and keeps the goals.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=16)
def _projector(steps: int, goal_steps: tuple[int, ...], degree: int, goal_weight: float) -> np.ndarray:
    """(T, T + S) float64 matrix M with smoothed = M @ [trajectory; goals] (least squares, then evaluated)."""
    tau = (np.arange(1, steps + 1) / steps)[:, None]  # (T, 1), 1 at the last step
    basis = tau ** np.arange(1, degree + 1)[None, :]  # (T, D)
    design = np.concatenate([basis, goal_weight * basis[list(goal_steps)]])  # (T + S, D)
    weights = np.concatenate([np.ones(steps), np.full(len(goal_steps), goal_weight)])
    fit = np.linalg.pinv(design) * weights[None, :]  # (D, T + S): coefficients from the weighted rows
    return basis @ fit


def smooth_trajectories(
    traj: np.ndarray, goal_sets: np.ndarray, goal_steps: tuple[int, ...], degree: int, goal_weight: float = 10.0
) -> np.ndarray:
    """traj: (B, K, T, 2) local positions at steps 1..T; goal_sets: (B, K, S, 2) the goals at ``goal_steps``
    (0-based indices into T) -> (B, K, T, 2) float64 smoothed positions."""
    b, k, t, _ = traj.shape
    m = _projector(t, tuple(int(s) for s in goal_steps), int(degree), float(goal_weight))
    stacked = np.concatenate([traj, goal_sets], axis=2).astype(np.float64)  # (B, K, T + S, 2)
    return np.einsum("ij,bkjc->bkic", m, stacked)
