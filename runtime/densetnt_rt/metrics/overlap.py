"""Overlap rate: does the most likely mode's box overlap another agent's ground-truth box?

As in Waymo's motion_metrics.cc (``ComputeOverlapRate``): the box of the target is centred on the most
likely mode at each step, sized by the target's length and width, and headed along the trajectory; it
is tested against the ground-truth box of every other agent valid at that step, at every step up to the
measured one. Boxes that only touch do not overlap (Waymo requires a positive intersection area).

Differences from Waymo, both deliberate: every step is checked (Waymo checks its 2 Hz points), and the
heading is the circular mean of the directions into and out of each point (Waymo averages the two
angles arithmetically, which breaks where they straddle +-pi). While the box does not move (both
neighbouring segments shorter than ``min_step_m``) it keeps the previous heading, starting from the
current one. Pass as ``others`` only the agents Waymo tests: those valid at the current step.

Rectangles are tested with the separating axis theorem, vectorised over agents and steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np

from densetnt_rt.metrics._validate import as_bool, as_float, same_shape

MIN_STEP_M: Final = 0.1


@dataclass(frozen=True)
class AgentBoxes:
    """Ground-truth boxes of N other agents over the T future steps.

    xy: (N, T, 2) float64 centres; heading: (N, T) float64 radians; length_m, width_m: (N,) float64;
    valid: (N, T) bool.
    """

    xy: np.ndarray
    heading: np.ndarray
    length_m: np.ndarray
    width_m: np.ndarray
    valid: np.ndarray

    def __post_init__(self) -> None:
        xy = as_float("AgentBoxes.xy", self.xy, 3, 2)
        n, t = xy.shape[:2]
        checked = {
            "xy": xy,
            "heading": same_shape("AgentBoxes.heading", as_float("AgentBoxes.heading", self.heading, 2), (n, t)),
            "length_m": same_shape("AgentBoxes.length_m", as_float("AgentBoxes.length_m", self.length_m, 1), (n,)),
            "width_m": same_shape("AgentBoxes.width_m", as_float("AgentBoxes.width_m", self.width_m, 1), (n,)),
            "valid": as_bool("AgentBoxes.valid", self.valid, (n, t)),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @property
    def num_steps(self) -> int:
        return int(self.xy.shape[1])


@dataclass(frozen=True)
class TargetBox:
    """The predicted agent: its box size and current pose. current_xy: (2,) float64."""

    length_m: float
    width_m: float
    current_xy: np.ndarray
    current_heading: float

    def __post_init__(self) -> None:
        if self.length_m <= 0 or self.width_m <= 0:
            raise ValueError(f"TargetBox: length_m and width_m must be positive, got {self.length_m, self.width_m}")
        object.__setattr__(self, "current_xy", as_float("TargetBox.current_xy", self.current_xy, 1, 2))


def trajectory_headings(
    traj: np.ndarray, current_xy: np.ndarray, current_heading: float, min_step_m: float = MIN_STEP_M
) -> np.ndarray:
    """Heading of a box driven along a trajectory.

    Args:
        traj: (T, 2) float64 future positions.
        current_xy: (2,) float64 current position (the point before ``traj[0]``).
        current_heading: heading used until the trajectory first moves, radians.
        min_step_m: segments shorter than this carry no direction.

    Returns:
        (T,) float64 headings, radians.
    """
    pts = np.concatenate([np.asarray(current_xy, dtype=np.float64)[None], traj])  # (T + 1, 2)
    seg = np.diff(pts, axis=0)  # (T, 2): seg[t] goes into point t
    length = np.linalg.norm(seg, axis=-1, keepdims=True)
    unit = np.where(length >= min_step_m, seg / np.maximum(length, 1e-12), 0.0)
    out_of = np.concatenate([unit[1:], np.zeros((1, 2))])  # segment leaving point t
    direction = unit + out_of  # (T, 2)
    moving = np.linalg.norm(direction, axis=-1) > 1e-9
    raw = np.arctan2(direction[:, 1], direction[:, 0])
    last = np.maximum.accumulate(np.where(moving, np.arange(len(raw)), -1))  # last moving step so far
    return np.where(last >= 0, raw[np.maximum(last, 0)], current_heading)


def boxes_overlap(
    center_a: np.ndarray,
    heading_a: np.ndarray,
    size_a: np.ndarray,
    center_b: np.ndarray,
    heading_b: np.ndarray,
    size_b: np.ndarray,
) -> np.ndarray:
    """Whether rotated rectangles overlap with positive area (separating axis theorem).

    Args:
        center_a: (..., 2) float64 centres; heading_a: (...) float64 radians; size_a: (..., 2) float64
            (length along the heading, width across it). Same for b; all broadcast together.

    Returns:
        (...) bool.
    """
    axes_a = _box_axes(np.asarray(heading_a, dtype=np.float64))  # (..., 2, 2)
    axes_b = _box_axes(np.asarray(heading_b, dtype=np.float64))
    axes = np.concatenate(np.broadcast_arrays(axes_a, axes_b), axis=-2)  # (..., 4, 2)
    d = np.asarray(center_b, dtype=np.float64) - np.asarray(center_a, dtype=np.float64)  # (..., 2)
    gap = np.abs(np.einsum("...j,...aj->...a", d, axes))  # (..., 4)
    reach = _half_extent(axes, axes_a, size_a) + _half_extent(axes, axes_b, size_b)  # (..., 4)
    return np.all(gap < reach, axis=-1)


def _box_axes(heading: np.ndarray) -> np.ndarray:
    """(..., 2, 2) unit vectors along and across the heading."""
    c, s = np.cos(heading), np.sin(heading)
    return np.stack([np.stack([c, s], axis=-1), np.stack([-s, c], axis=-1)], axis=-2)


def _half_extent(axes: np.ndarray, box_axes: np.ndarray, size: np.ndarray) -> np.ndarray:
    """(..., A) half-length of a box's projection on each of A axes."""
    dots = np.abs(np.einsum("...aj,...bj->...ab", axes, box_axes))  # (..., A, 2)
    return np.einsum("...ab,...b->...a", dots, 0.5 * np.asarray(size, dtype=np.float64))


def has_overlap(
    traj: np.ndarray,
    target: TargetBox,
    others: AgentBoxes,
    last_step: int | None = None,
    min_step_m: float = MIN_STEP_M,
) -> bool:
    """Whether a trajectory's box overlaps any valid other box at some step ``<= last_step``.

    Args:
        traj: (T, 2) float64 trajectory of the target (the most likely mode).
        target: size and current pose of the target.
        others: ground-truth boxes of the other agents, same T.
        last_step: last step checked (inclusive); None checks all T.
        min_step_m: see :func:`trajectory_headings`.
    """
    tr = as_float("traj", traj, 2, 2)
    t = tr.shape[0]
    if others.num_steps != t:
        raise ValueError(f"others has {others.num_steps} steps, the trajectory {t}")
    end = t if last_step is None else int(last_step) + 1
    if not 0 < end <= t:
        raise ValueError(f"last_step {last_step} is outside the {t} steps")
    heading = trajectory_headings(tr, target.current_xy, target.current_heading, min_step_m)[:end]  # (S,)
    size_a = np.array([target.length_m, target.width_m])
    size_b = np.stack([others.length_m, others.width_m], axis=-1)[:, None, :]  # (N, 1, 2)
    hit = boxes_overlap(
        tr[None, :end], heading[None], size_a, others.xy[:, :end], others.heading[:, :end], size_b
    )  # (N, S)
    return bool(np.any(hit & others.valid[:, :end]))


def most_likely_overlap(
    pred: np.ndarray,
    probs: np.ndarray,
    target: TargetBox,
    others: AgentBoxes,
    last_step: int | None = None,
) -> float:
    """1.0 if the most likely mode of pred (K, T, 2) (by probs (K,)) overlaps another box, else 0.0."""
    p = as_float("pred", pred, 3, 2)
    w = same_shape("probs", as_float("probs", probs, 1), (p.shape[0],))
    return float(has_overlap(p[int(np.argmax(w))], target, others, last_step))
