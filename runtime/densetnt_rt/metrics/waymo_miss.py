"""Waymo miss rate: is any mode within the lateral AND longitudinal thresholds at the measured step?

As in Waymo's motion_metrics.cc (``IsTruePositive``, ``SpeedScaleFactor``, ``GetChallengeConfig``):

- the error ``pred - gt`` at the measured step is rotated into the ground-truth heading frame *at that
  step*: longitudinal along the heading, lateral across it (left positive);
- a mode matches when ``|lateral| <= lateral_m * scale`` and ``|longitudinal| <= longitudinal_m * scale``
  (Waymo misses on ``>``, so an error exactly on the threshold matches);
- ``scale`` comes from the target's *current* speed: 0.5 at or below 1.4 m/s, 1.0 at or above 11 m/s,
  linear in between;
- a sample is a miss when no mode matches. When the ground truth is invalid at the measured step the
  sample is not counted: :func:`mode_matches` returns ``None`` and :func:`waymo_miss` returns NaN.

Headings are radians, counter-clockwise from the +x axis of the same frame as the positions. All K modes
given are scored; Waymo scores at most 6, so pass at most 6 to reproduce the challenge.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np

from densetnt_rt.metrics._validate import as_bool, as_float, batch_trajectories, check_step, same_shape

DT_S: Final = 0.1
SPEED_LOWER_MPS: Final = 1.4
SPEED_UPPER_MPS: Final = 11.0
SCALE_LOWER: Final = 0.5
SCALE_UPPER: Final = 1.0


@dataclass(frozen=True)
class MissThreshold:
    """Miss thresholds at one horizon, before speed scaling."""

    horizon_s: float
    lateral_m: float
    longitudinal_m: float

    def __post_init__(self) -> None:
        if self.horizon_s <= 0 or self.lateral_m <= 0 or self.longitudinal_m <= 0:
            raise ValueError(f"MissThreshold values must be positive, got {self}")

    @property
    def label(self) -> str:
        """Key suffix used in result dicts, e.g. ``"3s"``."""
        return f"{self.horizon_s:g}s"


WAYMO_MISS_THRESHOLDS: Final[tuple[MissThreshold, ...]] = (
    MissThreshold(3.0, 1.0, 2.0),
    MissThreshold(5.0, 1.8, 3.6),
    MissThreshold(8.0, 3.0, 6.0),
)


def horizon_step(horizon_s: float, dt_s: float = DT_S) -> int:
    """Future step index of a horizon: ``round(horizon_s / dt_s) - 1`` (3 s at 10 Hz -> 29)."""
    step = int(round(horizon_s / dt_s)) - 1
    if step < 0:
        raise ValueError(f"horizon {horizon_s} s is shorter than one step of {dt_s} s")
    return step


def speed_scale(speed_mps: float | np.ndarray) -> float | np.ndarray:
    """Threshold scale from the current speed: 0.5 at <= 1.4 m/s, 1.0 at >= 11 m/s, linear between."""
    scale = np.interp(speed_mps, [SPEED_LOWER_MPS, SPEED_UPPER_MPS], [SCALE_LOWER, SCALE_UPPER])
    return float(scale) if np.ndim(scale) == 0 else scale


def lateral_longitudinal(
    pred_xy: np.ndarray, gt_xy: np.ndarray, gt_heading: float | np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Error of predicted points in the ground-truth heading frame.

    Args:
        pred_xy: (..., K, 2) float64 predicted points.
        gt_xy: (..., 2) float64 ground-truth point.
        gt_heading: (...) float64 ground-truth heading, radians.

    Returns:
        lateral: (..., K) float64, positive to the left of the heading.
        longitudinal: (..., K) float64, positive ahead.
    """
    d = pred_xy - np.asarray(gt_xy)[..., None, :]  # (..., K, 2)
    c = np.cos(gt_heading)[..., None]
    s = np.sin(gt_heading)[..., None]
    return -d[..., 0] * s + d[..., 1] * c, d[..., 0] * c + d[..., 1] * s


def batch_mode_matches(
    pred: np.ndarray,
    gt: np.ndarray,
    gt_valid: np.ndarray,
    gt_heading: np.ndarray,
    current_speed_mps: np.ndarray,
    threshold: MissThreshold,
    dt_s: float = DT_S,
) -> tuple[np.ndarray, np.ndarray]:
    """Which modes match the ground truth at ``threshold``'s horizon, for a batch.

    Args:
        pred: (B, K, T, 2) float64 predicted trajectories.
        gt: (B, T, 2) float64 ground truth; gt_valid: (B, T) bool; gt_heading: (B, T) float64 radians.
        current_speed_mps: (B,) float64 speed at the current step.
        threshold: horizon and thresholds.
        dt_s: step length.

    Returns:
        matches: (B, K) bool (all False where not counted).
        counted: (B,) bool, False where the ground truth is invalid at the measured step.
    """
    p, g = batch_trajectories(pred, gt)
    b, _, t, _ = p.shape
    step = check_step(horizon_step(threshold.horizon_s, dt_s), t)
    counted = as_bool("gt_valid", gt_valid, (b, t))[:, step]
    heading = same_shape("gt_heading", as_float("gt_heading", gt_heading, 2), (b, t))[:, step]
    speed = same_shape("current_speed_mps", as_float("current_speed_mps", current_speed_mps, 1), (b,))
    lat, lon = lateral_longitudinal(p[:, :, step], g[:, step], heading)  # (B, K) each
    scale = np.asarray(speed_scale(speed))[:, None]  # (B, 1)
    within = (np.abs(lat) <= threshold.lateral_m * scale) & (np.abs(lon) <= threshold.longitudinal_m * scale)
    return within & counted[:, None], counted


def mode_matches(
    pred: np.ndarray,
    gt: np.ndarray,
    gt_valid: np.ndarray,
    gt_heading: np.ndarray,
    current_speed_mps: float,
    threshold: MissThreshold,
    dt_s: float = DT_S,
) -> np.ndarray | None:
    """(K,) bool: which modes of pred (K, T, 2) match gt (T, 2); None if the measured gt step is invalid."""
    matches, counted = batch_mode_matches(
        np.asarray(pred)[None],
        np.asarray(gt)[None],
        np.asarray(gt_valid)[None],
        np.asarray(gt_heading)[None],
        np.array([current_speed_mps], dtype=np.float64),
        threshold,
        dt_s,
    )
    return matches[0] if counted[0] else None


def waymo_miss(
    pred: np.ndarray,
    gt: np.ndarray,
    gt_valid: np.ndarray,
    gt_heading: np.ndarray,
    current_speed_mps: float,
    threshold: MissThreshold,
    dt_s: float = DT_S,
) -> float:
    """1.0 if no mode of pred (K, T, 2) matches, 0.0 if one does, NaN if the measured gt step is invalid."""
    matches = mode_matches(pred, gt, gt_valid, gt_heading, current_speed_mps, threshold, dt_s)
    return float("nan") if matches is None else float(not matches.any())
