"""Smooth completion: polynomial trajectories are kept, wobble is removed, goals are (nearly) kept."""

from __future__ import annotations

import numpy as np

from densetnt_rt.pipeline.smooth import smooth_trajectories

STEPS = (29, 49, 79)


def _jerk(traj: np.ndarray) -> float:
    return float(np.abs(np.diff(traj, n=3, axis=-2)).max())


def test_a_polynomial_path_through_its_goals_is_unchanged():
    t = np.arange(1, 81) / 80.0
    path = np.stack([3.0 * t**2 - 1.0 * t**3, 40.0 * t + 5.0 * t**2], -1)[None, None]  # (1, 1, 80, 2)
    out = smooth_trajectories(path, path[:, :, list(STEPS)], STEPS, degree=5)
    np.testing.assert_allclose(out, path, atol=1e-9)


def test_wobble_is_removed_and_goals_kept():
    t = np.arange(1, 81) / 80.0
    clean = np.stack([np.zeros(80), 60.0 * t], -1)
    wobble = clean + 0.2 * np.stack([(-1.0) ** np.arange(80), np.zeros(80)], -1)
    goals = clean[list(STEPS)][None, None]
    out = smooth_trajectories(wobble[None, None], goals, STEPS, degree=5)
    assert _jerk(out) < 0.01 * _jerk(wobble[None, None])
    np.testing.assert_allclose(out[0, 0, list(STEPS)], goals[0, 0], atol=0.05)
    np.testing.assert_allclose(out[0, 0], clean, atol=0.05)
