"""Tiny hand-built scenes for tests whose expected values are computed by hand."""

from __future__ import annotations

import numpy as np

from densetnt_rt.scene import Lane, MapData, Scene, Track


def straight_track(
    track_id: str,
    start_xy,
    velocity_xy,
    steps: int = 91,
    dt_s: float = 0.1,
    agent_type: str = "vehicle",
    length_m: float = 4.5,
    width_m: float = 2.0,
) -> Track:
    """A track moving at constant velocity from ``start_xy``; heading along the velocity."""
    t = np.arange(steps) * dt_s
    v = np.asarray(velocity_xy, dtype=np.float64)
    xy = np.asarray(start_xy, dtype=np.float64) + t[:, None] * v
    heading = np.full(steps, np.arctan2(v[1], v[0]))
    states = np.column_stack([xy, heading, np.tile(v, (steps, 1)), np.ones(steps)])
    return Track(track_id, agent_type, length_m, width_m, states)


def straight_road_scene(
    length_m: float = 200.0, heading_rad: float = 0.0, offset=(0.0, 0.0), width_m: float = 4.0
) -> Scene:
    """One straight lane along ``heading_rad`` through ``offset``; a target driving on it at 10 m/s from the
    lane start + 50 m (position at current index 10), and one slower car ahead."""
    d = np.array([np.cos(heading_rad), np.sin(heading_rad)])
    o = np.asarray(offset, dtype=np.float64)
    lane = Lane("lane0", np.stack([o, o + length_m * d]), width_m=width_m)
    target = straight_track("1", o + 49.0 * d, 10.0 * d)
    other = straight_track("2", o + 80.0 * d, 5.0 * d)
    return Scene("straight", 0.1, 10, (target, other), ("1",), MapData(lanes=(lane,)))
