"""Spread of the modes and smoothness of a trajectory: mean pairwise endpoint distance and RMS jerk."""

from __future__ import annotations

import numpy as np

from densetnt_rt.metrics._validate import as_float


def endpoint_spread_m(endpoints: np.ndarray) -> float:
    """Mean distance over the K (K - 1) / 2 pairs of mode endpoints.

    Args:
        endpoints: (K, 2) float64 positions of the K modes at one horizon.

    Returns:
        metres; 0.0 for a single mode.
    """
    e = as_float("endpoints", endpoints, 2, 2)
    if len(e) < 2:
        return 0.0
    d = np.linalg.norm(e[:, None] - e[None, :], axis=-1)
    return float(d[np.triu_indices(len(e), 1)].mean())


def rms_jerk_mps3(xy: np.ndarray, dt_s: float) -> float:
    """Root mean square of the jerk from third differences of positions sampled every ``dt_s``.

    Args:
        xy: (T, 2) float64 positions at consecutive steps (T >= 4).
        dt_s: seconds between steps.

    Returns:
        m/s^3; NaN when T < 4.
    """
    p = as_float("xy", xy, 2, 2)
    if len(p) < 4:
        return float("nan")
    jerk = np.diff(p, n=3, axis=0) / dt_s**3  # (T - 3, 2)
    return float(np.sqrt(np.mean(np.sum(jerk**2, axis=1))))
