"""Observed histories as the model reads them: recorded tracks' missing numbers repaired, not refused.

Trackers leave holes: a fresh track's velocity is not known yet, a sensor drop-out writes NaN into a state that
is still flagged valid. Scene files and the dataset readers refuse such numbers (the format says valid states are
finite), but an in-memory :class:`~densetnt_rt.scene.model.Scene` built from a live tracker reaches the
predictor as it is, so the vectoriser repairs what it reads.
"""

from __future__ import annotations

import numpy as np

from densetnt_rt.scene.model import HEADING, VALID, VX, VY, X, Y


def repair_histories(hist: np.ndarray, dt_s: float) -> np.ndarray:
    """hist (A, H, 6) float64 states ``x, y, heading, vx, vy, valid`` of the last H steps -> the same array,
    repaired in place where needed. A valid step whose position or heading is not finite counts as not observed
    (valid 0). A valid step whose velocity is not finite gets its positions' velocity: the displacement to the
    nearest earlier valid step over the time between them, else to the nearest later one, else zero. Non-finite
    numbers left on steps that are not observed become 0. Finite histories come back untouched (one check)."""
    if np.isfinite(hist[:, :, :VALID]).all():
        return hist
    valid = hist[:, :, VALID] > 0.5
    lost = valid & ~np.isfinite(hist[:, :, [X, Y, HEADING]]).all(-1)
    hist[lost, VALID] = 0.0
    valid &= ~lost
    for a, t in np.argwhere(valid & ~np.isfinite(hist[:, :, [VX, VY]]).all(-1)):
        hist[a, t, VX : VY + 1] = _position_velocity(hist[a], valid[a], int(t), dt_s)
    hist[~np.isfinite(hist)] = 0.0
    return hist


def _position_velocity(states: np.ndarray, valid: np.ndarray, t: int, dt_s: float) -> np.ndarray:
    """(2,) float64 velocity of step t from its displacement to the nearest other valid step: states (H, 6),
    valid (H,) bool."""
    earlier = np.flatnonzero(valid[:t])
    later = np.flatnonzero(valid[t + 1 :]) + t + 1
    other = earlier[-1] if len(earlier) else (later[0] if len(later) else None)
    if other is None:
        return np.zeros(2)
    return (states[t, [X, Y]] - states[other, [X, Y]]) / ((t - other) * dt_s)
