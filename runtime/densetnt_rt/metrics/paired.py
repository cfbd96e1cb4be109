"""Two predictors on the same targets: the ratio of their mean errors and how sure it is.

Real sets here are small (15 Waymo fixture targets, 55 Argoverse 2 tracks, 112 targets of the waymo_gd report
half), and a target's error is far from normal (a few far misses carry most of a mean), so "pack A is 8 % worse"
on one of them may be a single target. The interval below resamples whole scenes (targets of one scene share
its map and its traffic, so they are not independent draws) and reports where the ratio of the two means falls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MIN_SCENES = 8  # fewer scenes than this give no verdict


@dataclass(frozen=True)
class PairedRatio:
    """mean_a / mean_b over the n targets both scored, with its ``level`` interval [low, high] from a scene
    bootstrap; scenes: how many scenes those targets come from."""

    mean_a: float
    mean_b: float
    ratio: float
    low: float
    high: float
    n: int
    scenes: int
    level: float

    def verdict(self) -> str:
        """Worse / better when the whole interval lies above / below 1, else within noise; no verdict from fewer
        than :data:`MIN_SCENES` scenes (resampling two or three scenes gives a handful of distinct outcomes, not
        an interval)."""
        if self.scenes < MIN_SCENES:
            return f"too few scenes ({self.scenes})"
        if self.low > 1.0:
            return "worse"
        if self.high < 1.0:
            return "better"
        return "within noise"


def paired_ratio(
    a: np.ndarray, b: np.ndarray, scenes: np.ndarray, rounds: int = 4000, level: float = 0.95, seed: int = 0
) -> PairedRatio:
    """The ratio of means of per-target errors a and b (N,) float (NaN where a target was not scored at this
    horizon: dropped from both) with a percentile interval from ``rounds`` resamplings of the scenes (N,) labels
    (any hashable values), with replacement, each scene bringing all its targets. Deterministic for a seed.
    Raises ValueError for mismatched shapes or a NaN in only one of a pair (the two were not scored alike)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    labels = np.asarray(scenes)
    if a.shape != b.shape or a.ndim != 1 or labels.shape != a.shape:
        raise ValueError(f"paired_ratio: a {a.shape}, b {b.shape} and scenes {labels.shape} must be one (N,) shape")
    if not np.array_equal(np.isnan(a), np.isnan(b)):
        raise ValueError("paired_ratio: a and b must be scored on the same targets (NaN in one only)")
    keep = ~np.isnan(a)
    a, b, labels = a[keep], b[keep], labels[keep]
    if len(a) == 0:
        nan = float("nan")
        return PairedRatio(nan, nan, nan, nan, nan, 0, 0, level)
    _, group = np.unique(labels, return_inverse=True)
    sum_a, sum_b = np.bincount(group, weights=a), np.bincount(group, weights=b)  # (S,) per scene
    s = len(sum_a)
    rng = np.random.default_rng(seed)
    draws = rng.multinomial(s, np.full(s, 1.0 / s), size=rounds).astype(np.float64)  # (R, S) times drawn
    with np.errstate(divide="ignore", invalid="ignore"):
        boot = (draws @ sum_a) / (draws @ sum_b)  # (R,) sums over the same targets: their means' ratio
    boot = boot[np.isfinite(boot)]  # a draw of scenes whose b errors are all 0 has no ratio
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(boot, [tail, 1.0 - tail]) if len(boot) else (np.nan, np.nan)
    mean_a, mean_b = float(a.mean()), float(b.mean())
    ratio = mean_a / mean_b if mean_b > 0 else float("nan")
    return PairedRatio(mean_a, mean_b, ratio, float(low), float(high), int(len(a)), int(s), level)
