"""Evaluation metrics, implemented once in numpy for training, evaluation and benchmarks.

Inputs are plain arrays: pred (K, T, 2) float64, probs (K,) float64, gt (T, 2) float64, gt_valid (T,) bool,
with step 0 one step after the current one. Batch variants take a leading B axis.
"""

from densetnt_rt.metrics.aggregate import OVERALL, MetricAccumulator, add_horizon_means, finite_mean
from densetnt_rt.metrics.argoverse import (
    ArgoverseResult,
    ArgoverseVersion,
    argoverse_metrics,
    batch_argoverse_metrics,
    top_k_modes,
)
from densetnt_rt.metrics.coverage import COVERAGE_RADII_M, goal_coverage, nearest_candidate_distance_m
from densetnt_rt.metrics.displacement import (
    batch_min_ade_fde_av1,
    batch_min_ade_fde_av2,
    batch_waymo_min_ade_fde,
    displacement_errors,
    measured_steps,
    min_ade_fde_av1,
    min_ade_fde_av2,
    waymo_min_ade,
    waymo_min_fde,
)
from densetnt_rt.metrics.overlap import (
    AgentBoxes,
    TargetBox,
    boxes_overlap,
    has_overlap,
    most_likely_overlap,
    trajectory_headings,
)
from densetnt_rt.metrics.paired import MIN_SCENES, PairedRatio, paired_ratio
from densetnt_rt.metrics.smoothness import endpoint_spread_m, rms_jerk_mps3
from densetnt_rt.metrics.trajectory_type import TrajectoryType, classify_trajectory
from densetnt_rt.metrics.waymo import WaymoSampleResult, evaluate_waymo_sample
from densetnt_rt.metrics.waymo_map import MapAccumulator, average_precision, sample_outcomes
from densetnt_rt.metrics.waymo_miss import (
    WAYMO_MISS_THRESHOLDS,
    MissThreshold,
    batch_mode_matches,
    horizon_step,
    lateral_longitudinal,
    mode_matches,
    speed_scale,
    waymo_miss,
)

__all__ = [
    "COVERAGE_RADII_M",
    "MIN_SCENES",
    "OVERALL",
    "WAYMO_MISS_THRESHOLDS",
    "AgentBoxes",
    "ArgoverseResult",
    "ArgoverseVersion",
    "MapAccumulator",
    "MetricAccumulator",
    "MissThreshold",
    "PairedRatio",
    "TargetBox",
    "TrajectoryType",
    "WaymoSampleResult",
    "add_horizon_means",
    "argoverse_metrics",
    "average_precision",
    "batch_argoverse_metrics",
    "batch_min_ade_fde_av1",
    "batch_min_ade_fde_av2",
    "batch_mode_matches",
    "batch_waymo_min_ade_fde",
    "boxes_overlap",
    "classify_trajectory",
    "displacement_errors",
    "endpoint_spread_m",
    "evaluate_waymo_sample",
    "finite_mean",
    "goal_coverage",
    "has_overlap",
    "horizon_step",
    "lateral_longitudinal",
    "measured_steps",
    "min_ade_fde_av1",
    "min_ade_fde_av2",
    "mode_matches",
    "most_likely_overlap",
    "nearest_candidate_distance_m",
    "paired_ratio",
    "rms_jerk_mps3",
    "sample_outcomes",
    "speed_scale",
    "top_k_modes",
    "trajectory_headings",
    "waymo_min_ade",
    "waymo_min_fde",
    "waymo_miss",
]
