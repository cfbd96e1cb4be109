"""Goal coverage: whether the true position at a horizon lies near one of the dense goal candidates.

A goal-based predictor can only end a mode near a candidate it scored, so the share of targets whose true
position is within r metres of some candidate bounds what decoding can reach. Positions are metres, in one
frame (the Predictor's ``TargetPrediction.candidates`` are world coordinates, like the scene).
"""

from __future__ import annotations

from typing import Final

import numpy as np

from densetnt_rt.metrics._validate import as_float

COVERAGE_RADII_M: Final = (1.0, 2.0)


def nearest_candidate_distance_m(candidates: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance from each point to its nearest candidate.

    Args:
        candidates: (G, 2) float64 goal candidates (G may be 0).
        points: (H, 2) float64 true positions, e.g. at H horizons.

    Returns:
        (H,) float64 metres; inf for every point when there is no candidate.
    """
    c = as_float("candidates", candidates, 2, 2)
    p = as_float("points", points, 2, 2)
    if len(c) == 0:
        return np.full(len(p), np.inf)
    return np.linalg.norm(p[:, None, :] - c[None, :, :], axis=-1).min(axis=1)


def goal_coverage(candidates: np.ndarray, points: np.ndarray, radii_m=COVERAGE_RADII_M) -> np.ndarray:
    """Whether each point has a candidate within each radius (distance <= radius).

    Args:
        candidates: (G, 2) float64 goal candidates.
        points: (H, 2) float64 true positions.
        radii_m: (R,) radii in metres.

    Returns:
        (H, R) bool.
    """
    d = nearest_candidate_distance_m(candidates, points)
    return d[:, None] <= np.asarray(radii_m, dtype=np.float64)[None, :]
