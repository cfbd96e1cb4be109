"""Typed configuration of the synthetic traffic world.

Ranges are ``(low, high)`` tuples sampled uniformly per scene, road or agent. Every section has
``to_dict``/``from_dict`` (via :class:`SynthConfig`), so a training config can carry it as YAML.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, is_dataclass
from typing import Any

from densetnt_rt.errors import ConfigError
from densetnt_rt.scene.model import PREDICTED_TYPES

Range = tuple[float, float]
LAYOUTS = ("cross", "tee", "corridor", "grid", "roundabout", "bend")
TARGET_TYPES = PREDICTED_TYPES
# seed splits of the synthetic world: training scenes from TRAIN_SEED, validation from VAL_SEED, the benchmarks'
# test split from TEST_SEED (never trained or validated on)
TRAIN_SEED, VAL_SEED, TEST_SEED = 0, 100_000, 200_000


@dataclass(frozen=True)
class MapConfig:
    """Road network shape. Widths in metres, probabilities per road or junction."""

    layout_weights: Mapping[str, float] = field(
        default_factory=lambda: {
            "cross": 0.22,
            "tee": 0.17,
            "corridor": 0.2,
            "grid": 0.09,
            "roundabout": 0.07,
            "bend": 0.25,
        }
    )
    lane_width_m: Range = (3.0, 3.9)
    bike_lane_width_m: Range = (1.5, 2.0)
    parking_width_m: Range = (2.2, 2.6)
    sidewalk_width_m: Range = (2.0, 4.5)
    median_width_m: Range = (3.0, 3.6)
    segment_length_m: Range = (4.0, 40.0)
    long_segment_length_m: Range = (30.0, 120.0)
    p_long_segments: float = 0.3
    arm_length_m: Range = (160.0, 280.0)
    bend_length_m: Range = (300.0, 560.0)  # the "bend" layout: one long road, often a 45-65 mph expressway
    block_length_m: Range = (70.0, 180.0)
    corner_radius_m: Range = (4.0, 10.0)
    crosswalk_width_m: Range = (2.5, 4.0)
    roundabout_radius_m: Range = (11.0, 20.0)
    p_bike_lane: float = 0.3
    p_parking: float = 0.35
    p_median: float = 0.45
    p_pocket: float = 0.75
    p_one_way: float = 0.06
    p_crosswalk: float = 0.8
    p_curved_arm: float = 0.35
    driveways_per_100m: Range = (0.0, 2.5)
    p_parking_lot: float = 0.35
    point_spacing_m: float = 1.0
    crop_radius_m: Range = (175.0, 215.0)
    world_offset_m: float = 8000.0
    emit_sidewalk_outer: bool = False
    emit_drivable_areas: bool = True


@dataclass(frozen=True)
class LateralConfig:
    """How far drivers sit from the lane centreline: a per-driver bias, a slow wander along the road and
    corner cutting in junctions (towards the inside of the turn)."""

    bias_m: float = 0.22
    wander_m: float = 0.1
    wander_length_m: float = 60.0
    corner_cut_m: Range = (0.0, 0.9)


@dataclass(frozen=True)
class DriverConfig:
    """Intelligent-driver-model parameters, sampled per vehicle."""

    accel_mps2: Range = (1.6, 2.6)
    decel_mps2: Range = (1.5, 2.5)
    brake_start_mps2: Range = (0.8, 1.6)
    headway_s: Range = (1.0, 2.0)
    min_gap_m: Range = (1.5, 3.0)
    speed_factor: Range = (0.95, 1.25)
    lat_accel_mps2: Range = (2.0, 3.4)
    accel_noise_mps2: float = 0.25
    max_decel_mps2: float = 7.0
    stop_wait_s: Range = (0.3, 1.2)
    p_rolling_stop: float = 0.35
    gap_time_s: Range = (2.5, 4.5)


@dataclass(frozen=True)
class TrafficConfig:
    """Vehicle population and route choice."""

    vehicles_per_lane_km: Range = (5.0, 24.0)
    max_vehicles: int = 90
    turn_weights: Mapping[str, float] = field(
        default_factory=lambda: {"straight": 0.58, "left": 0.19, "right": 0.2, "uturn": 0.03}
    )
    p_lane_change: float = 0.3
    lane_change_s: Range = (3.0, 6.0)
    parking_occupancy: Range = (0.15, 0.9)
    p_pull_in: float = 0.15  # a moving vehicle turns into a free spot on its right (curb, driveway, lot)
    p_pull_out: float = 0.2  # a parked vehicle near the scene's focus pulls out into traffic
    p_right_on_red: float = 0.5
    warmup_s: float = 2.5
    sim_dt_s: float = 0.2
    driver: DriverConfig = field(default_factory=DriverConfig)
    lateral: LateralConfig = field(default_factory=LateralConfig)


@dataclass(frozen=True)
class PedestrianConfig:
    count: tuple[int, int] = (0, 28)
    speed_mps: Range = (1.05, 1.6)
    p_slow: float = 0.03
    p_jogger: float = 0.03
    p_standing: float = 0.25
    p_group: float = 0.25
    p_pause: float = 0.12
    p_turn_back: float = 0.12
    p_jaywalk: float = 0.05
    wander_m: float = 0.12


@dataclass(frozen=True)
class CyclistConfig:
    count: tuple[int, int] = (0, 5)
    speed_mps: Range = (2.8, 6.3)
    p_sidewalk: float = 0.15


@dataclass(frozen=True)
class ObserveConfig:
    """Waymo-like time layout and tracker imperfections."""

    dt_s: float = 0.1
    num_steps: int = 91
    current_index: int = 10
    position_noise_m: Range = (0.03, 0.12)
    noise_correlation: float = 0.9
    heading_noise_rad: Range = (0.001, 0.006)
    pedestrian_heading_noise_rad: Range = (0.005, 0.02)
    velocity_noise_mps: Range = (0.01, 0.05)
    range_m: Range = (80.0, 130.0)  # recorded tracks stay within ~140 m of the SDC; the map crop reaches past it
    p_dropout_per_track: float = 0.12
    dropout_steps: tuple[int, int] = (1, 6)
    p_late_appearance: float = 0.08
    occlusions_per_min: float = 2.0
    occlusion_s: Range = (0.3, 3.0)
    occlusion_reference_m: float = 135.0  # occlusions grow with (distance / this)^2, whatever the range


@dataclass(frozen=True)
class TargetConfig:
    """How ``targets`` are chosen, like Waymo's tracks_to_predict: candidates are valid now and for at least
    ``min_future_valid`` of the future; weight per type, times ``p_stationary`` for agents that hardly move and
    ``p_partial_future`` for ones not valid over the whole future."""

    max_targets: int = 8
    type_weights: Mapping[str, float] = field(
        default_factory=lambda: {"vehicle": 1.0, "pedestrian": 1.0, "cyclist": 1.0}
    )
    min_future_valid: float = 0.5
    p_partial_future: float = 0.04
    p_stationary: float = 0.1
    max_distance_m: float = 55.0
    boost_count: int = 6


@dataclass(frozen=True)
class SynthConfig:
    """Everything :func:`densetnt.synth.generate_scene` needs.

    Seeds ``k * scenes_per_map`` .. ``(k + 1) * scenes_per_map - 1`` share one road network (different
    traffic on it); ``map_seed`` instead fixes one road network for every seed.
    """

    map: MapConfig = field(default_factory=MapConfig)
    traffic: TrafficConfig = field(default_factory=TrafficConfig)
    pedestrians: PedestrianConfig = field(default_factory=PedestrianConfig)
    cyclists: CyclistConfig = field(default_factory=CyclistConfig)
    observe: ObserveConfig = field(default_factory=ObserveConfig)
    targets: TargetConfig = field(default_factory=TargetConfig)
    map_seed: int | None = None
    scenes_per_map: int = 4

    def __post_init__(self) -> None:
        _validate(self)

    def to_dict(self) -> dict[str, Any]:
        return _plain(asdict(self))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> SynthConfig:
        return _build(cls, d, "synth")


def _validate(c: SynthConfig) -> None:
    unknown = set(c.map.layout_weights) - set(LAYOUTS)
    if unknown:
        raise ConfigError(f"synth.map.layout_weights: unknown layouts {sorted(unknown)} (expected {LAYOUTS})")
    if sum(c.map.layout_weights.values()) <= 0:
        raise ConfigError("synth.map.layout_weights: weights must not all be zero")
    bad_types = set(c.targets.type_weights) - set(TARGET_TYPES)
    if bad_types:
        raise ConfigError(f"synth.targets.type_weights: unknown types {sorted(bad_types)}")
    o = c.observe
    if not 0 <= o.current_index < o.num_steps:
        raise ConfigError("synth.observe: need 0 <= current_index < num_steps")
    if o.dt_s <= 0 or c.traffic.sim_dt_s <= 0:
        raise ConfigError("synth: observe.dt_s and traffic.sim_dt_s must be positive")
    if c.scenes_per_map < 1:
        raise ConfigError("synth.scenes_per_map must be >= 1")
    if not 1 <= c.targets.max_targets <= 32:
        raise ConfigError("synth.targets.max_targets must be in 1..32")
    lo, hi = c.map.lane_width_m
    if not 2.0 <= lo <= hi <= 6.0:
        raise ConfigError("synth.map.lane_width_m must satisfy 2 <= low <= high <= 6")


def _plain(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, tuple):
        return list(x)
    return x


def _build(cls: type, d: Mapping[str, Any], where: str) -> Any:
    if not isinstance(d, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(d).__name__}")
    known = {f.name: f for f in fields(cls)}
    unknown = set(d) - set(known)
    if unknown:
        raise ConfigError(f"{where}: unknown keys {sorted(unknown)}")
    defaults = cls()
    kwargs: dict[str, Any] = {}
    for name, value in d.items():
        current = getattr(defaults, name)
        if is_dataclass(current):
            kwargs[name] = _build(type(current), value, f"{where}.{name}")
        elif isinstance(current, tuple):
            if not isinstance(value, (list, tuple)) or len(value) != len(current):
                raise ConfigError(f"{where}.{name}: expected a list of {len(current)} numbers")
            kwargs[name] = tuple(type(current[0])(v) for v in value)
        elif isinstance(current, Mapping):
            kwargs[name] = {str(k): float(v) for k, v in dict(value).items()}
        else:
            kwargs[name] = value
    return cls(**kwargs)
