"""Training-time scene augmentation that prepares a model for real maps: map attributes that other sources do
not carry, and map elements missing around where the target goes.

Drawn once per scene (seeded by its scenario id), so the cache holds the augmented samples and resumed runs see
the same scenes. Deployment never augments.
"""

from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np

from densetnt_rt.errors import ConfigError
from densetnt_rt.scene import Scene
from densetnt_rt.scene.model import VALID

PROBABILITY_FIELDS = ("map_attribute_dropout", "map_element_dropout")


@dataclass(frozen=True)
class AugmentConfig:
    """map_attribute_dropout: probability that a scene loses its junction flags, stop-sign lane links, signal
    states, lane connectivity and speed limits (what the GPUDrive / Nocturne Waymo maps lack).
    map_element_dropout: probability that a scene loses every lane, road line and road edge within
    ``element_dropout_radius_m`` of a target's true 8 s position (maps that end, lots the map omits), so the
    goal scorer learns off-map futures from the kinematic envelope's candidates."""

    map_attribute_dropout: float = 0.0
    map_element_dropout: float = 0.0
    element_dropout_radius_m: float = 15.0

    def __post_init__(self) -> None:
        for name in PROBABILITY_FIELDS:
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(f"data.augment.{name} must be within [0, 1]")
        if self.element_dropout_radius_m <= 0:
            raise ConfigError("data.augment.element_dropout_radius_m must be positive")

    @property
    def active(self) -> bool:
        return any(getattr(self, n) > 0 for n in PROBABILITY_FIELDS)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> AugmentConfig:
        unknown = set(d) - {f.name for f in fields(cls)}
        if unknown:
            raise ConfigError(f"data.augment: unknown keys {sorted(unknown)}")
        return cls(**d)


def augment_scene(scene: Scene, config: AugmentConfig, target_ids: list[str]) -> Scene:
    """``scene`` with this scene's draw of the augmentations applied (unchanged when none is active)."""
    if not config.active:
        return scene
    digest = hashlib.sha256(scene.scenario_id.encode()).digest()
    rng = np.random.default_rng(int.from_bytes(digest[:8], "little"))
    drop_attrs, drop_elems = rng.random(2) < [config.map_attribute_dropout, config.map_element_dropout]
    if drop_attrs:
        scene = strip_map_attributes(scene)
    if drop_elems and target_ids:
        ends = [_last_valid_xy(scene, t) for t in target_ids]
        scene = drop_map_near(
            scene, np.array([e for e in ends if e is not None]).reshape(-1, 2), config.element_dropout_radius_m
        )
    return scene


def strip_map_attributes(scene: Scene) -> Scene:
    """No junction flags, connectivity, speed limits, stop-sign lane links or signal states (geometry kept)."""
    lanes = tuple(
        replace(
            l,
            predecessors=(),
            successors=(),
            left_neighbors=(),
            right_neighbors=(),
            is_intersection=False,
            speed_limit_mps=None,
        )
        for l in scene.map.lanes
    )
    stops = tuple(replace(s, lanes=()) for s in scene.map.stop_signs)
    return replace(scene, map=replace(scene.map, lanes=lanes, stop_signs=stops), signals=())


def drop_map_near(scene: Scene, points: np.ndarray, radius_m: float) -> Scene:
    """Without the lanes, road lines and road edges that pass within ``radius_m`` of any of ``points``
    ((N, 2) float64 world)."""
    if len(points) == 0:
        return scene

    def far(xy: np.ndarray) -> bool:
        return bool(_distance_to_polyline_m(points, xy).min() > radius_m)

    m = scene.map
    lanes = tuple(l for l in m.lanes if far(l.centerline))
    kept = {l.id for l in lanes}
    signals = tuple(s for s in scene.signals if s.lane in kept)
    new_map = replace(
        m,
        lanes=lanes,
        road_lines=tuple(p for p in m.road_lines if far(p.points)),
        road_edges=tuple(p for p in m.road_edges if far(p.points)),
    )
    return replace(scene, map=new_map, signals=signals)


def _distance_to_polyline_m(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """(N,) distance of each of ``points`` ((N, 2)) to the segments of ``polyline`` ((P, 2), P >= 1)."""
    a, b = polyline[:-1], polyline[1:]
    if len(a) == 0:
        return np.linalg.norm(points - polyline[0], axis=1)
    ab = b - a  # (S, 2)
    ap = points[:, None, :] - a[None]  # (N, S, 2)
    t = np.clip((ap * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0.0, 1.0)
    return np.linalg.norm(ap - t[..., None] * ab, axis=-1).min(axis=1)


def _last_valid_xy(scene: Scene, track_id: str) -> np.ndarray | None:
    """(2,) float64 the track's last valid position after the current step, or None."""
    future = scene.track(track_id).states[scene.current_index + 1 :]
    idx = np.flatnonzero(future[:, VALID] > 0.5)
    return future[idx[-1], :2].copy() if len(idx) else None
