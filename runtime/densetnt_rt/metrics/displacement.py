"""Displacement errors: minADE and minFDE in the Waymo and Argoverse conventions.

Positions are metres in one frame. Step ``t`` of a prediction and step ``t`` of the ground truth are the
same instant; index 0 is the first future step (one step after the current one).

- Waymo (motion_metrics.cc): for each mode, ADE is the mean error over the *valid* ground-truth steps up
  to and including the measured step, FDE the error at the measured step (only if that step is valid);
  each is then minimised over the modes independently. No valid step gives NaN.
- Argoverse 1: minFDE is the best final error; minADE is the ADE *of that same mode*.
- Argoverse 2: minADE and minFDE are minimised over the modes independently.

Batch functions do the work; the per-sample functions call them with a batch of one.
"""

from __future__ import annotations

import numpy as np

from densetnt_rt.metrics._validate import as_bool, batch_trajectories, check_step


def displacement_errors(pred: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """Euclidean error of every mode at every step.

    Args:
        pred: (..., K, T, 2) float64 predicted trajectories.
        gt: (..., T, 2) float64 ground-truth trajectory.

    Returns:
        (..., K, T) float64 errors in metres.
    """
    return np.linalg.norm(pred - gt[..., None, :, :], axis=-1)


def measured_steps(horizon_step: int, stride: int = 1) -> np.ndarray:
    """Steps that minADE averages over: ``stride - 1, 2 * stride - 1, ..., horizon_step``.

    ``stride = 1`` uses every step; ``stride = 5`` on 10 Hz predictions uses exactly the 2 Hz steps the
    Waymo challenge scores (0.5 s, 1.0 s, ...).

    Returns:
        (S,) int64 step indices, the last one ``horizon_step``.
    """
    if stride < 1 or (horizon_step + 1) % stride != 0:
        raise ValueError(f"stride {stride} does not divide horizon_step + 1 = {horizon_step + 1}")
    return np.arange(stride - 1, horizon_step + 1, stride)


def batch_waymo_min_ade_fde(
    pred: np.ndarray, gt: np.ndarray, gt_valid: np.ndarray, horizon_step: int, stride: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Waymo minADE and minFDE at one measured step for a batch.

    Args:
        pred: (B, K, T, 2) float64 predicted trajectories.
        gt: (B, T, 2) float64 ground truth.
        gt_valid: (B, T) bool validity of the ground truth.
        horizon_step: measured step index (29, 49, 79 for 3, 5, 8 s at 10 Hz).
        stride: see :func:`measured_steps`.

    Returns:
        min_ade: (B,) float64, NaN where no step up to ``horizon_step`` is valid.
        min_fde: (B,) float64, NaN where ``horizon_step`` itself is invalid.
    """
    p, g = batch_trajectories(pred, gt)
    valid = as_bool("gt_valid", gt_valid, g.shape[:2])
    steps = measured_steps(check_step(horizon_step, g.shape[1]), stride)
    err = displacement_errors(p[:, :, steps], g[:, steps])  # (B, K, S)
    v = valid[:, steps]  # (B, S)
    count = v.sum(axis=-1)  # (B,)
    ade = np.where(v[:, None], err, 0.0).sum(axis=-1) / np.maximum(count, 1)[:, None]  # (B, K)
    min_ade = np.where(count > 0, ade.min(axis=-1), np.nan)
    min_fde = np.where(v[:, -1], err[:, :, -1].min(axis=-1), np.nan)
    return min_ade, min_fde


def waymo_min_ade(pred: np.ndarray, gt: np.ndarray, gt_valid: np.ndarray, horizon_step: int, stride: int = 1) -> float:
    """Waymo minADE of one sample: pred (K, T, 2), gt (T, 2), gt_valid (T,) bool. NaN if nothing valid."""
    ade, _ = batch_waymo_min_ade_fde(
        np.asarray(pred)[None], np.asarray(gt)[None], np.asarray(gt_valid)[None], horizon_step, stride
    )
    return float(ade[0])


def waymo_min_fde(pred: np.ndarray, gt: np.ndarray, gt_valid: np.ndarray, horizon_step: int) -> float:
    """Waymo minFDE of one sample: pred (K, T, 2), gt (T, 2), gt_valid (T,) bool. NaN if the step is invalid."""
    _, fde = batch_waymo_min_ade_fde(
        np.asarray(pred)[None], np.asarray(gt)[None], np.asarray(gt_valid)[None], horizon_step
    )
    return float(fde[0])


def batch_min_ade_fde_av1(pred: np.ndarray, gt: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Argoverse 1: minFDE and the ADE of the min-FDE mode, over all T steps.

    Args:
        pred: (B, K, T, 2) float64 predicted trajectories.
        gt: (B, T, 2) float64 fully valid ground truth.

    Returns:
        min_ade: (B,) float64 ADE of the best-final mode.
        min_fde: (B,) float64 best final error.
        best: (B,) int64 index of the min-FDE mode (the first one on ties).
    """
    p, g = batch_trajectories(pred, gt)
    err = displacement_errors(p, g)  # (B, K, T)
    best = err[:, :, -1].argmin(axis=-1)  # (B,)
    rows = np.arange(err.shape[0])
    return err.mean(axis=-1)[rows, best], err[rows, best, -1], best


def batch_min_ade_fde_av2(pred: np.ndarray, gt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Argoverse 2: minADE and minFDE minimised independently over the modes.

    Args:
        pred: (B, K, T, 2) float64 predicted trajectories.
        gt: (B, T, 2) float64 fully valid ground truth.

    Returns:
        min_ade: (B,) float64; min_fde: (B,) float64.
    """
    p, g = batch_trajectories(pred, gt)
    err = displacement_errors(p, g)  # (B, K, T)
    return err.mean(axis=-1).min(axis=-1), err[:, :, -1].min(axis=-1)


def min_ade_fde_av1(pred: np.ndarray, gt: np.ndarray) -> tuple[float, float]:
    """Argoverse 1 (minADE, minFDE) of one sample: pred (K, T, 2), gt (T, 2)."""
    ade, fde, _ = batch_min_ade_fde_av1(np.asarray(pred)[None], np.asarray(gt)[None])
    return float(ade[0]), float(fde[0])


def min_ade_fde_av2(pred: np.ndarray, gt: np.ndarray) -> tuple[float, float]:
    """Argoverse 2 (minADE, minFDE) of one sample: pred (K, T, 2), gt (T, 2)."""
    ade, fde = batch_min_ade_fde_av2(np.asarray(pred)[None], np.asarray(gt)[None])
    return float(ade[0]), float(fde[0])
