"""Waymo mAP and soft mAP: average precision per trajectory-shape bucket, pooled over samples.

As in Waymo's motion_metrics.cc (``ComputeMeanAveragePrecision``, ``ComputePrCurve``, ``ComputeMapMetric``):

- per sample, the modes are sorted by confidence (descending); the first mode that matches (the miss
  criterion of :mod:`densetnt_rt.metrics.waymo_miss` at that horizon) is a true positive, every other
  mode a false positive. Soft mAP drops the later *matching* modes instead of counting them as false
  positives; non-matching modes stay false positives in both;
- a sample whose ground truth is invalid at the measured step adds nothing; every other sample adds one
  ground-truth positive to its bucket;
- per bucket, all samples' modes are pooled and sorted by confidence (ties: false positives first), and
  AP is the area under the interpolated precision-recall curve (precision made non-increasing from the
  right, PASCAL VOC all-point style); recall divides by the bucket's number of positives;
- mAP is the mean AP over the buckets that received samples;
- right U-turns are binned with right turns, as Waymo does (``merge_right_u_turn=False`` keeps them apart).

Confidences are used as given (they need not sum to 1), as Waymo does. Where no bucket has samples the
mAP is NaN (Waymo reports 0.0), so an empty horizon does not drag an average down.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from densetnt_rt.metrics._validate import as_bool, as_float
from densetnt_rt.metrics.trajectory_type import TrajectoryType


def _sorted_flags(probs: np.ndarray, matches: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Modes sorted by confidence: (K,) confidences, (K,) hard true positives, (K,) kept-in-soft flags."""
    p = as_float("probs", probs, 1)
    m = as_bool("matches", matches, p.shape)
    order = np.argsort(-p, kind="stable")
    p, m = p[order], m[order]
    seen = np.cumsum(m)  # matches so far, this one included
    return p, m & (seen == 1), ~(m & (seen > 1))


def sample_outcomes(probs: np.ndarray, matches: np.ndarray, soft: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The (confidence, true-positive) samples one prediction contributes.

    Args:
        probs: (K,) float64 mode confidences.
        matches: (K,) bool, which modes match the ground truth.
        soft: drop the later matching modes instead of counting them as false positives.

    Returns:
        confidences: (M,) float64 in descending order; true_positive: (M,) bool; M = K, or fewer if soft.
    """
    p, tp, keep = _sorted_flags(probs, matches)
    return (p[keep], tp[keep]) if soft else (p, tp)


def average_precision(confidences: np.ndarray, true_positive: np.ndarray, num_positives: int) -> float:
    """Area under the interpolated precision-recall curve of pooled samples.

    Args:
        confidences: (N,) float64 sample confidences (any order).
        true_positive: (N,) bool.
        num_positives: number of ground-truth positives (recall denominator), > 0.

    Returns:
        AP in [0, 1]; 0.0 when there are no samples.
    """
    c = as_float("confidences", confidences, 1)
    tp = as_bool("true_positive", true_positive, c.shape)
    if c.size == 0:
        return 0.0
    if num_positives <= 0:
        raise ValueError(f"num_positives must be positive, got {num_positives}")
    order = np.lexsort((tp, -c))  # confidence descending, then false positives first
    hits = np.cumsum(tp[order])  # (N,)
    precision = hits / np.arange(1, c.size + 1)
    recall = hits / num_positives
    envelope = np.maximum.accumulate(precision[::-1])[::-1]
    return float(np.sum(np.diff(recall, prepend=0.0) * envelope))


@dataclass
class _Bucket:
    confidences: list[np.ndarray] = field(default_factory=list)
    hard_tp: list[np.ndarray] = field(default_factory=list)
    soft_keep: list[np.ndarray] = field(default_factory=list)
    num_positives: int = 0

    def ap(self, soft: bool) -> float:
        c = np.concatenate(self.confidences)
        tp = np.concatenate(self.hard_tp)
        if soft:
            keep = np.concatenate(self.soft_keep)
            c, tp = c[keep], tp[keep]
        return average_precision(c, tp, self.num_positives)


class MapAccumulator:
    """Collects samples of one horizon, then computes AP per bucket, mAP and soft mAP."""

    def __init__(self, merge_right_u_turn: bool = True) -> None:
        self.merge_right_u_turn = merge_right_u_turn
        self._buckets: dict[TrajectoryType, _Bucket] = {}

    def add(self, probs: np.ndarray, matches: np.ndarray | None, trajectory_type: TrajectoryType | None) -> None:
        """Add one sample.

        Args:
            probs: (K,) float64 mode confidences.
            matches: (K,) bool from :func:`~densetnt_rt.metrics.waymo_miss.mode_matches`; None (gt invalid
                at the measured step) adds nothing.
            trajectory_type: bucket from :func:`~densetnt_rt.metrics.trajectory_type.classify_trajectory`;
                None (no valid future) adds nothing.
        """
        if matches is None or trajectory_type is None:
            return
        if self.merge_right_u_turn and trajectory_type is TrajectoryType.RIGHT_U_TURN:
            trajectory_type = TrajectoryType.RIGHT_TURN
        p, tp, keep = _sorted_flags(probs, matches)
        bucket = self._buckets.setdefault(TrajectoryType(trajectory_type), _Bucket())
        bucket.confidences.append(p)
        bucket.hard_tp.append(tp)
        bucket.soft_keep.append(keep)
        bucket.num_positives += 1

    def merge(self, other: MapAccumulator) -> None:
        """Pool ``other``'s samples into this accumulator (e.g. to pool agent types)."""
        for kind, src in other._buckets.items():
            dst = self._buckets.setdefault(kind, _Bucket())
            dst.confidences += src.confidences
            dst.hard_tp += src.hard_tp
            dst.soft_keep += src.soft_keep
            dst.num_positives += src.num_positives

    @property
    def num_samples(self) -> int:
        """Number of counted samples (ground-truth positives) over all buckets."""
        return sum(b.num_positives for b in self._buckets.values())

    def average_precisions(self, soft: bool = False) -> dict[TrajectoryType, float]:
        """AP of every bucket that received samples."""
        return {kind: bucket.ap(soft) for kind, bucket in self._buckets.items()}

    def mean_average_precision(self, soft: bool = False) -> float:
        """Mean AP over the buckets that received samples; NaN when there are none."""
        aps = list(self.average_precisions(soft).values())
        return float(np.mean(aps)) if aps else float("nan")
