"""Two small built-in scenes that every export runs through the whole runtime pipeline (vectoriser, goal
sampler, three-stage decoding) on torch and onnxruntime, so that a bundle is checked on scene-shaped inputs
even when no recorded data is at hand."""

from __future__ import annotations

import numpy as np

from densetnt_rt.scene import Lane, MapData, Polygon, Polyline, Scene, Track

STEPS = 91
CURRENT = 10
DT_S = 0.1


def _track(track_id: str, agent_type: str, start_xy, velocity_xy, size=(4.5, 2.0), valid_from: int = 0) -> Track:
    """Constant velocity from ``start_xy`` at step 0, heading along the velocity; invalid before ``valid_from``."""
    t = np.arange(STEPS) * DT_S
    v = np.asarray(velocity_xy, dtype=np.float64)
    xy = np.asarray(start_xy, dtype=np.float64) + t[:, None] * v
    heading = np.full(STEPS, np.arctan2(v[1], v[0]) if np.any(v) else 0.0)
    valid = (np.arange(STEPS) >= valid_from).astype(np.float64)
    return Track(track_id, agent_type, size[0], size[1], np.column_stack([xy, heading, np.tile(v, (STEPS, 1)), valid]))


def _line(x0: float, y0: float, x1: float, y1: float, n: int = 2) -> np.ndarray:
    return np.column_stack([np.linspace(x0, x1, n), np.linspace(y0, y1, n)])


def straight_road() -> Scene:
    """Two lanes along +x with road edges; a vehicle target at 12 m/s, a slower car ahead, a car that appears
    late (short history) and a parked car."""
    lanes = (
        Lane("l0", _line(-100, 0, 200, 0), width_m=3.5, successors=()),
        Lane("l1", _line(-100, 3.5, 200, 3.5), width_m=3.5, left_neighbors=(), right_neighbors=("l0",)),
    )
    edges = (
        Polyline("e0", _line(-100, -1.75, 200, -1.75), "road_edge"),
        Polyline("e1", _line(-100, 5.25, 200, 5.25), "road_edge"),
    )
    tracks = (
        _track("t", "vehicle", (-12.0, 0.0), (12.0, 0.0)),
        _track("a", "vehicle", (15.0, 3.5), (8.0, 0.0)),
        _track("b", "vehicle", (-30.0, 3.5), (14.0, 0.0), valid_from=8),
        _track("c", "vehicle", (40.0, -2.5), (0.0, 0.0)),
    )
    return Scene("probe_straight", DT_S, CURRENT, tracks, ("t",), MapData(lanes=lanes, road_edges=edges))


def crossing() -> Scene:
    """A four-way junction with a left-turn arc and a crosswalk; a vehicle target approaching it, a pedestrian
    target on the crosswalk and a crossing cyclist."""
    arc = np.column_stack([np.cos(np.linspace(-np.pi / 2, 0, 12)), np.sin(np.linspace(-np.pi / 2, 0, 12))])
    turn = np.array([-8.0, 8.0]) + 8.0 * arc  # from the west approach, left towards +y
    lanes = (
        Lane("we", _line(-120, -1.75, 120, -1.75), width_m=3.5),
        Lane("ew", _line(120, 1.75, -120, 1.75), width_m=3.5),
        Lane("sn", _line(1.75, -120, 1.75, 120), width_m=3.5),
        Lane("ns", _line(-1.75, 120, -1.75, -120), width_m=3.5),
        Lane("turn", turn, width_m=3.5, is_intersection=True),
    )
    walk = Polygon("cw", np.array([[8.0, -6.0], [11.0, -6.0], [11.0, 6.0], [8.0, 6.0]]))
    lines = (Polyline("stop", _line(-8, -3.5, -8, 0), "solid_white"),)
    tracks = (
        _track("v", "vehicle", (-30.0, -1.75), (8.0, 0.0)),
        _track("p", "pedestrian", (9.5, -7.0), (0.0, 1.2), size=(0.6, 0.6)),
        _track("c", "cyclist", (1.75, -25.0), (0.0, 5.0), size=(1.8, 0.7)),
        _track("w", "vehicle", (40.0, 1.75), (-6.0, 0.0)),
    )
    return Scene(
        "probe_crossing", DT_S, CURRENT, tracks, ("v", "p"), MapData(lanes=lanes, road_lines=lines, crosswalks=(walk,))
    )


def probe_scenes() -> list[Scene]:
    return [straight_road(), crossing()]
