"""All Waymo per-sample metrics of one prediction, keyed the way :class:`MetricAccumulator` expects.

Keys are ``"<metric>@<horizon>"`` with horizon labels from the thresholds (``"3s"``, ``"5s"``, ``"8s"``):
``minADE``, ``minFDE``, ``MR`` (1.0 miss, 0.0 hit) and, when boxes are given, ``OR`` (overlap up to that
horizon). A value is NaN where the ground truth does not allow measuring it (see the modules of each
metric). ``matches`` holds the per-mode match flags that mAP needs, None where not counted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt_rt.metrics._validate import as_float, same_shape
from densetnt_rt.metrics.displacement import batch_waymo_min_ade_fde
from densetnt_rt.metrics.overlap import AgentBoxes, TargetBox, most_likely_overlap
from densetnt_rt.metrics.waymo_miss import DT_S, WAYMO_MISS_THRESHOLDS, MissThreshold, horizon_step, mode_matches


@dataclass(frozen=True)
class WaymoSampleResult:
    """values: ``{"minADE@3s": ..., ...}``; matches: ``{"3s": (K,) bool or None, ...}``."""

    values: dict[str, float]
    matches: dict[str, np.ndarray | None]


def evaluate_waymo_sample(
    pred: np.ndarray,
    probs: np.ndarray,
    gt: np.ndarray,
    gt_valid: np.ndarray,
    gt_heading: np.ndarray,
    current_speed_mps: float,
    *,
    thresholds: tuple[MissThreshold, ...] = WAYMO_MISS_THRESHOLDS,
    dt_s: float = DT_S,
    stride: int = 1,
    target: TargetBox | None = None,
    others: AgentBoxes | None = None,
) -> WaymoSampleResult:
    """Waymo metrics of one sample at every horizon of ``thresholds``.

    Args:
        pred: (K, T, 2) float64 predicted trajectories; probs: (K,) float64 confidences.
        gt: (T, 2) float64 ground truth; gt_valid: (T,) bool; gt_heading: (T,) float64 radians.
        current_speed_mps: target speed at the current step (scales the miss thresholds).
        thresholds: horizons and miss thresholds.
        dt_s: step length; stride: minADE step stride (5 reproduces the 2 Hz challenge from 10 Hz).
        target, others: boxes for the overlap rate; ``OR`` keys are left out unless both are given.
    """
    p = as_float("pred", pred, 3, 2)
    w = same_shape("probs", as_float("probs", probs, 1), (p.shape[0],))
    values: dict[str, float] = {}
    matches: dict[str, np.ndarray | None] = {}
    for th in thresholds:
        step = horizon_step(th.horizon_s, dt_s)
        ade, fde = batch_waymo_min_ade_fde(p[None], np.asarray(gt)[None], np.asarray(gt_valid)[None], step, stride)
        m = mode_matches(p, gt, gt_valid, gt_heading, current_speed_mps, th, dt_s)
        values[f"minADE@{th.label}"] = float(ade[0])
        values[f"minFDE@{th.label}"] = float(fde[0])
        values[f"MR@{th.label}"] = float("nan") if m is None else float(not m.any())
        if target is not None and others is not None:
            values[f"OR@{th.label}"] = most_likely_overlap(p, w, target, others, step)
        matches[th.label] = m
    return WaymoSampleResult(values=values, matches=matches)
