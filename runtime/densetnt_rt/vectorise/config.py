"""Vectoriser configuration (stored in every checkpoint and in ``model.json``)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from densetnt_rt.errors import ConfigError


@dataclass(frozen=True)
class VectoriserConfig:
    """How a scene becomes polylines in the target frame.

    The submap is the circle of ``radius_m`` centred ``center_ahead_m`` in front of the target (paper: 80 m at
    (0, 30 m)). Lanes and other map polylines are resampled every ``point_spacing_m`` and cut into segments of
    ``points_per_segment`` points that share their end points, so a segment has ``points_per_segment - 1``
    vectors. Agents keep their last ``history_steps`` observed states.

    With ``submap_horizon_s`` > 0 the circle is stretched forward, by target speed, into a capsule (the points
    within ``radius_m`` of the segment from (0, ``center_ahead_m``) to (0, ``center_ahead_m`` + extra)) whose
    front edge lies ``speed * submap_horizon_s * submap_speed_factor + submap_margin_m`` ahead, so that a fast
    car's endpoint is inside (a 30 m/s car covers 240 m in 8 s; the circle reaches 110 m). 0 keeps the circle.

    ``frame``: "target" writes every vector in the target frame (the paper); "polyline" writes each polyline's
    vectors in its own frame (origin at its anchor, its heading along +y; see :mod:`densetnt_rt.vectorise.poses`),
    so a polyline's vectors do not depend on the target and the encoder can be shared by every target of a scene.

    ``lane_route``: also give each target every polyline's relation to its own lane over the lane graph
    (:mod:`~densetnt_rt.vectorise.lane_route`; a ``model.goal_route: lane`` model reads it).
    """

    radius_m: float = 80.0
    center_ahead_m: float = 30.0
    history_steps: int = 11
    point_spacing_m: float = 1.0
    points_per_segment: int = 10
    include_road_edges: bool = True
    include_road_lines: bool = True
    include_crosswalks: bool = True
    submap_horizon_s: float = 0.0
    submap_speed_factor: float = 1.2
    submap_margin_m: float = 20.0
    frame: str = "target"
    lane_route: bool = False

    def __post_init__(self) -> None:
        if self.radius_m <= 0 or self.point_spacing_m <= 0:
            raise ConfigError("vectoriser: radius_m and point_spacing_m must be positive")
        if self.history_steps < 1:
            raise ConfigError("vectoriser: history_steps must be >= 1")
        if self.points_per_segment < 2:
            raise ConfigError("vectoriser: points_per_segment must be >= 2")
        if self.submap_horizon_s < 0 or self.submap_speed_factor < 0 or self.submap_margin_m < 0:
            raise ConfigError("vectoriser: submap_horizon_s, submap_speed_factor and submap_margin_m must be >= 0")
        if self.frame not in ("target", "polyline"):
            raise ConfigError(f"vectoriser: frame must be 'target' or 'polyline', got {self.frame!r}")

    def submap_extra_m(self, speed_mps: float) -> float:
        """How far (m) the submap's capsule reaches beyond the circle's front for a target at ``speed_mps``."""
        if self.submap_horizon_s <= 0:
            return 0.0
        front_m = speed_mps * self.submap_horizon_s * self.submap_speed_factor + self.submap_margin_m
        return max(0.0, front_m - (self.center_ahead_m + self.radius_m))

    @property
    def max_vectors(self) -> int:
        """V: vectors per polyline (an agent has history_steps - 1, a map segment points_per_segment - 1)."""
        return max(self.history_steps - 1, self.points_per_segment - 1, 1)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> VectoriserConfig:
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ConfigError(f"vectoriser: unknown keys {sorted(unknown)}")
        return cls(**d)
