"""Argoverse 1 and 2 metrics: minADE, minFDE, miss rate and brier-minFDE at K modes.

- The K most probable modes are kept (K = 6 by default; fewer if fewer are given), and their
  probabilities are normalised to sum to 1 (uniform if they sum to 0).
- minFDE is the best final error over those modes; a sample is a miss when minFDE > 2.0 m.
- minADE: Argoverse 1 takes the ADE of the min-FDE mode, Argoverse 2 the independent minimum.
- brier-minFDE = minFDE + (1 - p)^2 with p the normalised probability of the min-FDE mode.

The ground truth is the fully valid focal/scored track over the T future steps given (60 in both
datasets); use the Waymo functions for ground truth with gaps.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Final

import numpy as np

from densetnt_rt.metrics._validate import as_float, batch_trajectories, same_shape
from densetnt_rt.metrics.displacement import batch_min_ade_fde_av1, batch_min_ade_fde_av2

DEFAULT_K: Final = 6
MISS_THRESHOLD_M: Final = 2.0


class ArgoverseVersion(str, Enum):
    AV1 = "av1"
    AV2 = "av2"


@dataclass(frozen=True)
class ArgoverseResult:
    """Per-sample Argoverse metrics; ``miss`` is 1.0 or 0.0."""

    min_ade: float
    min_fde: float
    miss: float
    brier_min_fde: float


def top_k_modes(pred: np.ndarray, probs: np.ndarray, k: int = DEFAULT_K) -> tuple[np.ndarray, np.ndarray]:
    """The k most probable modes with normalised probabilities.

    Args:
        pred: (B, K, T, 2) float64 predicted trajectories.
        probs: (B, K) float64 mode scores (non-negative, any scale).
        k: number of modes kept (all if K < k).

    Returns:
        pred: (B, k', T, 2) float64 in descending probability; probs: (B, k') float64 summing to 1.
    """
    if k < 1:
        raise ValueError(f"k must be at least 1, got {k}")
    p = as_float("pred", pred, 4, 2)
    w = same_shape("probs", as_float("probs", probs, 2), p.shape[:2])
    if np.any(w < 0):
        raise ValueError("probs must be non-negative")
    order = np.argsort(-w, axis=1, kind="stable")[:, :k]  # (B, k')
    w = np.take_along_axis(w, order, axis=1)
    total = w.sum(axis=1, keepdims=True)
    w = np.where(total > 0, w / np.where(total > 0, total, 1.0), 1.0 / w.shape[1])
    return np.take_along_axis(p, order[:, :, None, None], axis=1), w


def batch_argoverse_metrics(
    pred: np.ndarray,
    probs: np.ndarray,
    gt: np.ndarray,
    k: int = DEFAULT_K,
    version: ArgoverseVersion | str = ArgoverseVersion.AV2,
    miss_threshold_m: float = MISS_THRESHOLD_M,
) -> dict[str, np.ndarray]:
    """Argoverse metrics for a batch.

    Args:
        pred: (B, K, T, 2) float64 predicted trajectories.
        probs: (B, K) float64 mode scores.
        gt: (B, T, 2) float64 ground truth.
        k: modes kept; version: "av1" or "av2" minADE; miss_threshold_m: miss when minFDE exceeds it.

    Returns:
        ``{"minADE", "minFDE", "MR", "brier_minFDE"}`` each (B,) float64.
    """
    p, w = top_k_modes(pred, probs, k)
    p, g = batch_trajectories(p, gt)
    av1_ade, min_fde, best = batch_min_ade_fde_av1(p, g)
    if ArgoverseVersion(version) is ArgoverseVersion.AV1:
        min_ade = av1_ade
    else:
        min_ade, _ = batch_min_ade_fde_av2(p, g)
    p_best = w[np.arange(w.shape[0]), best]
    return {
        "minADE": min_ade,
        "minFDE": min_fde,
        "MR": (min_fde > miss_threshold_m).astype(np.float64),
        "brier_minFDE": min_fde + (1.0 - p_best) ** 2,
    }


def argoverse_metrics(
    pred: np.ndarray,
    probs: np.ndarray,
    gt: np.ndarray,
    k: int = DEFAULT_K,
    version: ArgoverseVersion | str = ArgoverseVersion.AV2,
    miss_threshold_m: float = MISS_THRESHOLD_M,
) -> ArgoverseResult:
    """Argoverse metrics of one sample: pred (K, T, 2), probs (K,), gt (T, 2)."""
    out = batch_argoverse_metrics(
        np.asarray(pred)[None], np.asarray(probs)[None], np.asarray(gt)[None], k, version, miss_threshold_m
    )
    return ArgoverseResult(
        min_ade=float(out["minADE"][0]),
        min_fde=float(out["minFDE"][0]),
        miss=float(out["MR"][0]),
        brier_min_fde=float(out["brier_minFDE"][0]),
    )
