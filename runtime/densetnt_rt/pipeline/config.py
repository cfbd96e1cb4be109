"""Decoding configuration: goals per stage, NMS radii, K, goal-set suppression (stored in ``model.json``)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from densetnt_rt.errors import ConfigError

REACH_CENTERS = ("start", "extrapolated")


@dataclass(frozen=True)
class DecodeConfig:
    """How scores become K trajectories.

    ``goals_per_stage`` N goals survive NMS at each of the 3 s, 5 s and 8 s stages (N^3 goal sets).
    ``nms_radius_m`` per stage is scaled by the target's current speed like Waymo's miss thresholds
    (x0.5 at <= ``slow_speed_mps``, x1.0 at >= ``fast_speed_mps``, linear between).
    A selected goal scores the probability mass it suppresses (``goal_score="mass"``) or its own
    probability (``"point"``). Goal sets whose 8 s goals lie within ``set_nms_radius_m`` (speed-scaled; 0
    disables) of a better set's are skipped while ranking. ``snap_final_to_goal`` replaces the last
    trajectory point by the 8 s goal (as the official implementation does). ``refine_radius_m`` > 0 moves each
    selected goal to the probability-weighted mean of the candidates within that radius (a sub-grid position
    for a peak between grid points); 0 keeps the candidates themselves. ``reach_m`` > 0 scores, at each stage,
    only the candidates within ``reach_m + reach_speed_factor * v * dt + reach_accel_mps2 / 2 * dt^2`` of the
    stage's start points (the target, then the previous stage's goals; :mod:`~densetnt_rt.pipeline.reach`); 0
    scores every candidate. Without the acceleration term a standing target cannot get past ``reach_m`` in 3 s.
    ``reach_center`` "start" centres that disk on the start point (as above); "extrapolated" centres it where
    the start point's velocity (the target's for the 3 s stage, the prefix's mean over its last interval later)
    carries it in ``dt``, joined by a disk of ``reach_m`` around the start point itself (a target that stops).
    ``smooth_degree`` > 0 projects each completed trajectory onto polynomials of that degree in time through the
    current position and (weighted) its goal set (:mod:`~densetnt_rt.pipeline.smooth`); 0 keeps the completer's.
    ``coarse_stride`` > 1 scores, at each stage, only every ``coarse_stride``-th lattice cell along both axes (each
    standing for the cells around it), then moves each goal of the K chosen sets to the best cell of its window
    (:mod:`~densetnt_rt.pipeline.coarse`); 1 scores every candidate, as the paper does.
    How the defaults and each pack's values were chosen: docs/decisions.md.
    """

    goals_per_stage: int = 6
    k: int = 6
    nms_radius_m: tuple[float, float, float] = (2.0, 3.6, 6.0)
    slow_speed_mps: float = 1.4
    fast_speed_mps: float = 11.0
    goal_score: str = "mass"
    set_nms_radius_m: float = 3.0
    snap_final_to_goal: bool = True
    refine_radius_m: float = 0.0
    reach_m: float = 5.0
    reach_speed_factor: float = 1.5
    reach_accel_mps2: float = 0.0
    reach_center: str = "start"
    smooth_degree: int = 0
    coarse_stride: int = 1

    def __post_init__(self) -> None:
        if self.goals_per_stage < 1 or self.k < 1:
            raise ConfigError("decode: goals_per_stage and k must be >= 1")
        if self.k > self.goals_per_stage**3:
            raise ConfigError(f"decode: k={self.k} exceeds goals_per_stage^3={self.goals_per_stage**3}")
        if len(self.nms_radius_m) != 3 or min(self.nms_radius_m) < 0:
            raise ConfigError("decode: nms_radius_m needs 3 non-negative radii")
        if self.refine_radius_m < 0:
            raise ConfigError("decode: refine_radius_m must be >= 0")
        if self.reach_m < 0 or self.reach_speed_factor < 0 or self.reach_accel_mps2 < 0:
            raise ConfigError("decode: reach_m, reach_speed_factor and reach_accel_mps2 must be >= 0")
        if 0 < self.reach_m <= self.refine_radius_m:  # a refined goal must have its own candidate in reach
            raise ConfigError("decode: reach_m must exceed refine_radius_m (or be 0: no reach pruning)")
        if not 0 <= self.smooth_degree <= 12:
            raise ConfigError("decode: smooth_degree must be within 0-12 (0: off)")
        if not 1 <= self.coarse_stride <= 4:
            raise ConfigError(
                f"decode: coarse_stride must be within 1-4 (1: every candidate), got {self.coarse_stride}"
            )
        if self.reach_center not in REACH_CENTERS:
            raise ConfigError(f"decode: reach_center must be one of {REACH_CENTERS}, got {self.reach_center!r}")
        if self.goal_score not in ("mass", "point"):
            raise ConfigError(f"decode: goal_score must be 'mass' or 'point', got {self.goal_score!r}")
        object.__setattr__(self, "nms_radius_m", tuple(float(r) for r in self.nms_radius_m))

    def speed_scale(self, speed_mps):
        """Waymo's speed scaling of thresholds: 0.5 slow, 1.0 fast, linear between. Works on arrays."""
        import numpy as np

        lo, hi = self.slow_speed_mps, self.fast_speed_mps
        return np.clip(0.5 + 0.5 * (np.asarray(speed_mps, dtype=np.float64) - lo) / (hi - lo), 0.5, 1.0)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["nms_radius_m"] = list(self.nms_radius_m)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> DecodeConfig:
        unknown = set(d) - {f.name for f in fields(cls)}
        if unknown:
            raise ConfigError(f"decode: unknown keys {sorted(unknown)}")
        d = dict(d)
        if "nms_radius_m" in d:
            d["nms_radius_m"] = tuple(d["nms_radius_m"])
        return cls(**d)
