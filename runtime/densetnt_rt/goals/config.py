"""Goal-candidate sampling configuration (stored in checkpoints and ``model.json``)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any, Literal

from densetnt_rt.errors import ConfigError


@dataclass(frozen=True)
class GoalConfig:
    """Where goal candidates go.

    dense: every ``spacing_m`` on a grid (``lattice``: "target", aligned with the target frame as in the paper;
    "scene", aligned with the world axes through world (0, 0), the same cells for every target of a scene, so work
    per cell can be shared across targets), kept where it lies on a lane's surface
    (within half the lane width of the centreline, plus ``spacing_m * sqrt(2) / 2`` so that every point of the
    surface is within that distance of a candidate), in driveways/parking areas, on crosswalks when
    ``include_crosswalks``, and within ``free_space_radius_m`` of the target whatever the map says (pedestrians
    walk off the lanes; vehicles stop and park where they are, in lots and on shoulders the map may not hold).
    sparse (TNT): points on lane centrelines every ``sparse_spacing_m``.
    A target with no candidate in its submap gets the fallback: grid points within ``fallback_radius_m`` of its
    constant-velocity path over ``fallback_horizon_s``.
    Kinematic envelope (``envelope_horizon_s`` > 0, dense mode): whatever the map holds, every cell of
    the ``envelope_spacing_m`` grid (a multiple of ``spacing_m``) that the target can reach within the horizon
    along an arc from its current pose with bounded curvature (lateral acceleration ``envelope_lat_accel_mps2``
    at its current speed, turning radius >= ``envelope_min_turn_radius_m``) and arc length <= v t + a t^2 / 2
    (``envelope_accel_mps2``), widened by ``envelope_margin_m`` + ``envelope_margin_per_m`` per metre travelled.
    It covers the futures the map does not hold: map tiles that end, parking lots, lanes the map omits. On the
    scene lattice its cells (laid out in the target frame) are snapped to the nearest scene cell.
    ``own_position`` (scene lattice): the target's current position joins its candidates off the lattice, since
    no cell is there (the nearest is up to ``spacing_m / sqrt(2)`` away) and a target that stays put must be
    predictable where it stands; on the target lattice that is cell (0, 0), a candidate when the free-space disk
    holds it, as in the paper. A target with no candidate at all gets its position alone, on either lattice.
    """

    mode: Literal["dense", "sparse"] = "dense"
    spacing_m: float = 1.0
    lattice: Literal["target", "scene"] = "target"
    sparse_spacing_m: float = 3.0
    include_driveways: bool = True
    include_crosswalks: bool = False
    free_space_radius_m: float = 0.0
    fallback_radius_m: float = 15.0
    fallback_horizon_s: float = 8.0
    envelope_horizon_s: float = 0.0
    envelope_spacing_m: float = 2.0
    envelope_accel_mps2: float = 2.0
    envelope_lat_accel_mps2: float = 2.5
    envelope_min_turn_radius_m: float = 5.0
    envelope_margin_m: float = 1.0
    envelope_margin_per_m: float = 0.03
    own_position: bool = True

    def __post_init__(self) -> None:
        if self.mode not in ("dense", "sparse"):
            raise ConfigError(f"goals: mode must be 'dense' or 'sparse', got {self.mode!r}")
        if self.lattice not in ("target", "scene"):
            raise ConfigError(f"goals: lattice must be 'target' or 'scene', got {self.lattice!r}")
        if self.spacing_m <= 0 or self.sparse_spacing_m <= 0 or self.fallback_radius_m <= 0:
            raise ConfigError("goals: spacings and fallback_radius_m must be positive")
        if self.envelope_horizon_s > 0:
            ratio = self.envelope_spacing_m / self.spacing_m
            if ratio < 1 or abs(ratio - round(ratio)) > 1e-9:
                raise ConfigError("goals: envelope_spacing_m must be a whole multiple of spacing_m")
            if (
                min(self.envelope_lat_accel_mps2, self.envelope_min_turn_radius_m) <= 0
                or min(self.envelope_accel_mps2, self.envelope_margin_m, self.envelope_margin_per_m) < 0
            ):
                raise ConfigError("goals: envelope accelerations, turn radius and margins must be positive")

    @classmethod
    def for_agent_type(cls, agent_type: str, **overrides: Any) -> GoalConfig:
        """Defaults per agent type: pedestrians also get crosswalks and a 15 m free-space disk, cyclists a 5 m
        disk, vehicles a 3 m disk."""
        base = cls()
        if agent_type == "vehicle":
            base = replace(base, free_space_radius_m=3.0)
        elif agent_type == "pedestrian":
            base = replace(base, include_crosswalks=True, free_space_radius_m=15.0)
        elif agent_type == "cyclist":
            base = replace(base, free_space_radius_m=5.0)
        return replace(base, **overrides)

    def to_dict(self) -> dict[str, Any]:
        """Every field; ``lattice`` and ``own_position`` (which only the scene lattice reads) only when the lattice
        is not the paper's (so older bundles, caches and readers match)."""
        d = asdict(self)
        if d["lattice"] == "target":
            del d["lattice"], d["own_position"]
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> GoalConfig:
        unknown = set(d) - {f.name for f in fields(cls)}
        if unknown:
            raise ConfigError(f"goals: unknown keys {sorted(unknown)}")
        return cls(**d)
