"""Small hand-made scenes for training tests: straight or bending roads, a target with a known future."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from densetnt_rt.scene import Lane, MapData, Scene, Track, save_scene
from tests.scenes import straight_track


def turning_track(
    track_id: str,
    start_xy,
    heading_rad: float,
    speed_mps: float,
    yaw_rate: float,
    steps: int = 91,
    dt_s: float = 0.1,
    agent_type: str = "vehicle",
) -> Track:
    """Constant speed and yaw rate from ``start_xy`` (yaw_rate 0: a straight line)."""
    h = heading_rad + yaw_rate * dt_s * np.arange(steps)
    v = speed_mps * np.stack([np.cos(h), np.sin(h)], 1)
    xy = np.asarray(start_xy, dtype=np.float64) + np.concatenate([[[0.0, 0.0]], np.cumsum(v[:-1] * dt_s, 0)])
    states = np.column_stack([xy, h, v, np.ones(steps)])
    return Track(track_id, agent_type, 4.5, 2.0, states)


def road_scene(seed: int) -> Scene:
    """A lane laid along the target's own path (straight or bending), plus a parallel lane and a second car."""
    rng = np.random.default_rng(seed)
    heading = rng.uniform(-np.pi, np.pi)
    speed = rng.uniform(4.0, 14.0)
    yaw = rng.choice([0.0, 0.0, 0.06, -0.06])
    start = rng.uniform(-500, 500, 2)
    long = turning_track("lane", start, heading, speed, yaw, steps=300)
    lane_pts = long.states[::5, :2]
    normal = np.array([-np.sin(heading), np.cos(heading)]) * 3.5
    lanes = (Lane("l0", lane_pts, width_m=3.5), Lane("l1", lane_pts + normal, width_m=3.5))
    target = Track("t", "vehicle", 4.5, 2.0, long.states[40:131].copy())
    other = straight_track(
        "o",
        start + normal + 30 * np.array([np.cos(heading), np.sin(heading)]),
        speed * 0.5 * np.array([np.cos(heading), np.sin(heading)]),
    )
    return Scene(f"road{seed}", 0.1, 10, (target, other), ("t",), MapData(lanes=lanes))


def write_scenes(folder: Path, seeds) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for s in seeds:
        p = folder / f"road{s}.json"
        save_scene(road_scene(s), p)
        paths.append(p)
    return paths
