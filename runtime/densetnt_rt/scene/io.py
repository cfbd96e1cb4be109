"""Reading and writing ``densetnt.scene/1`` files (JSON, plain or gzip), with field-level validation.

Every problem with a file is an :class:`~densetnt_rt.errors.InputError` whose message names the file
and the field, e.g. ``scene.json: tracks[3].states[7]: expected 6 numbers, got 5``.
"""

from __future__ import annotations

import gzip
import json
import os
from typing import Any

import numpy as np

from densetnt_rt.atomic import atomic_write_bytes
from densetnt_rt.jsonfile import read_json
from densetnt_rt.scene.model import (
    AGENT_TYPES,
    LANE_TYPES,
    SCENE_FORMAT,
    SIGNAL_STATES,
    Lane,
    MapData,
    Polygon,
    Polyline,
    Scene,
    SignalState,
    StopSign,
    Track,
)
from densetnt_rt.scene.validate import COORD_LIMIT_M, HEADING_LIMIT_RAD, SIZE_LIMIT_M, SPEED_LIMIT_MPS, Fields


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read and validate one scene file (``.json`` or gzip-compressed ``.json.gz``)."""
    return scene_from_dict(read_json(path), str(path))


def save_scene(scene: Scene, path: str | os.PathLike[str], *, indent: int | None = None) -> None:
    """Write ``scene`` atomically; gzip when ``path`` ends with ``.gz``."""
    text = json.dumps(scene_to_dict(scene), indent=indent, allow_nan=False, separators=(",", ":"))
    data = text.encode("utf-8")
    if str(path).endswith(".gz"):
        data = gzip.compress(data, compresslevel=6, mtime=0)
    atomic_write_bytes(path, data)


def scene_from_dict(doc: Any, name: str = "<scene>") -> Scene:
    """Validate a parsed JSON document and build a :class:`Scene`."""
    f = Fields(name, doc, "")
    fmt = f.str("format")
    if fmt != SCENE_FORMAT:
        f.fail("format", f"expected {SCENE_FORMAT!r}, got {fmt!r}")
    dt_s = f.number("dt_s", positive=True, maximum=60.0)
    current = f.integer("current_index", minimum=0)
    tracks = tuple(_track(t, current) for t in f.list("tracks"))
    num_steps = {t.states.shape[0] for t in tracks}
    if len(num_steps) > 1:
        f.fail("tracks", f"all tracks must have the same number of states, got {sorted(num_steps)}")
    ids = [t.id for t in tracks]
    seen: set[str] = set()
    for i, tid in enumerate(ids):
        if tid in seen:
            f.fail(f"tracks[{i}].id", f"duplicate track id {tid!r}")
        seen.add(tid)
    targets = tuple(f.str_list("targets"))
    if not targets:
        f.fail("targets", "at least one target is required")
    by_id = {t.id: t for t in tracks}
    for i, tid in enumerate(targets):
        if tid not in by_id:
            f.fail(f"targets[{i}]", f"{tid!r} is not the id of a track")
        if not by_id[tid].valid[current]:
            f.fail(f"targets[{i}]", f"track {tid!r} has no valid state at current_index {current}")
    if len(set(targets)) != len(targets):
        f.fail("targets", "duplicate target ids")
    sdc = f.optional_str("sdc")
    if sdc is not None and sdc not in by_id:
        f.fail("sdc", f"{sdc!r} is not the id of a track")
    map_data = _map(f.child("map")) if f.has("map") else MapData()
    signals = tuple(_signal(s) for s in f.list("signals", default=[]))
    return Scene(
        scenario_id=f.str("scenario_id"),
        dt_s=dt_s,
        current_index=current,
        tracks=tracks,
        targets=targets,
        map=map_data,
        sdc=sdc,
        signals=signals,
        source=f.optional_str("source"),
    )


def _track(f: Fields, current: int) -> Track:
    track_type = f.str("type")
    if track_type not in AGENT_TYPES:
        f.fail("type", f"unknown agent type {track_type!r} (expected one of {', '.join(AGENT_TYPES)})")
    states = f.matrix(
        "states",
        columns=6,
        limits=(COORD_LIMIT_M, COORD_LIMIT_M, HEADING_LIMIT_RAD, SPEED_LIMIT_MPS, SPEED_LIMIT_MPS, float("inf")),
    )
    if states.shape[0] <= current:
        f.fail("states", f"{states.shape[0]} states but current_index is {current}")
    bad = ~np.isin(states[:, 5], (0.0, 1.0))
    if bad.any():
        f.fail(f"states[{int(np.argmax(bad))}][5]", "valid must be 0 or 1")
    return Track(
        id=f.str("id"),
        type=track_type,
        length_m=f.number("length_m", positive=True, maximum=SIZE_LIMIT_M),
        width_m=f.number("width_m", positive=True, maximum=SIZE_LIMIT_M),
        states=states,
    )


def _map(f: Fields) -> MapData:
    return MapData(
        lanes=tuple(_lane(x) for x in f.list("lanes", default=[])),
        road_lines=tuple(_polyline(x) for x in f.list("road_lines", default=[])),
        road_edges=tuple(_polyline(x) for x in f.list("road_edges", default=[])),
        crosswalks=tuple(_polygon(x) for x in f.list("crosswalks", default=[])),
        drivable_areas=tuple(_polygon(x) for x in f.list("drivable_areas", default=[])),
        driveways=tuple(_polygon(x) for x in f.list("driveways", default=[])),
        stop_signs=tuple(_stop_sign(x) for x in f.list("stop_signs", default=[])),
    )


def _lane(f: Fields) -> Lane:
    lane_type = f.str("type", default="vehicle")
    if lane_type not in LANE_TYPES:
        f.fail("type", f"unknown lane type {lane_type!r} (expected one of {', '.join(LANE_TYPES)})")
    return Lane(
        id=f.str("id"),
        centerline=f.matrix("centerline", columns=2, min_rows=2),
        type=lane_type,
        predecessors=tuple(f.str_list("predecessors", default=[])),
        successors=tuple(f.str_list("successors", default=[])),
        left_neighbors=tuple(f.str_list("left_neighbors", default=[])),
        right_neighbors=tuple(f.str_list("right_neighbors", default=[])),
        is_intersection=f.bool("is_intersection", default=False),
        width_m=f.optional_number("width_m", positive=True, maximum=SIZE_LIMIT_M),
        speed_limit_mps=f.optional_number("speed_limit_mps", positive=True, maximum=SPEED_LIMIT_MPS),
    )


def _polyline(f: Fields) -> Polyline:
    return Polyline(
        id=f.str("id"), points=f.matrix("points", columns=2, min_rows=2), type=f.str("type", default="unknown")
    )


def _polygon(f: Fields) -> Polygon:
    return Polygon(id=f.str("id"), points=f.matrix("polygon", columns=2, min_rows=3))


def _stop_sign(f: Fields) -> StopSign:
    pos = f.matrix("position", columns=2, vector=True)
    return StopSign(id=f.str("id"), position=pos, lanes=tuple(f.str_list("lanes", default=[])))


def _signal(f: Fields) -> SignalState:
    state = f.str("state")
    if state not in SIGNAL_STATES:
        f.fail("state", f"unknown signal state {state!r} (expected one of {', '.join(SIGNAL_STATES)})")
    stop = (
        f.matrix("stop_point", columns=2, vector=True)
        if f.has("stop_point") and f.raw("stop_point") is not None
        else None
    )
    return SignalState(lane=f.str("lane"), state=state, stop_point=stop)


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """The JSON document of ``scene`` (floats rounded to the micrometre, ``valid`` as 0/1)."""
    m = scene.map
    doc: dict[str, Any] = {
        "format": SCENE_FORMAT,
        "scenario_id": scene.scenario_id,
        "source": scene.source,
        "dt_s": scene.dt_s,
        "current_index": scene.current_index,
        "sdc": scene.sdc,
        "targets": list(scene.targets),
        "tracks": [
            {
                "id": t.id,
                "type": t.type,
                "length_m": _r(t.length_m),
                "width_m": _r(t.width_m),
                "states": _rows(t.states),
            }
            for t in scene.tracks
        ],
        "map": {
            "lanes": [_lane_doc(lane) for lane in m.lanes],
            "road_lines": [{"id": p.id, "type": p.type, "points": _rows(p.points)} for p in m.road_lines],
            "road_edges": [{"id": p.id, "type": p.type, "points": _rows(p.points)} for p in m.road_edges],
            "crosswalks": [{"id": p.id, "polygon": _rows(p.points)} for p in m.crosswalks],
            "drivable_areas": [{"id": p.id, "polygon": _rows(p.points)} for p in m.drivable_areas],
            "driveways": [{"id": p.id, "polygon": _rows(p.points)} for p in m.driveways],
            "stop_signs": [{"id": s.id, "position": _rows(s.position), "lanes": list(s.lanes)} for s in m.stop_signs],
        },
        "signals": [
            {"lane": s.lane, "state": s.state, "stop_point": None if s.stop_point is None else _rows(s.stop_point)}
            for s in scene.signals
        ],
    }
    if doc["source"] is None:
        del doc["source"]
    if doc["sdc"] is None:
        del doc["sdc"]
    return doc


def _lane_doc(lane: Lane) -> dict[str, Any]:
    return {
        "id": lane.id,
        "type": lane.type,
        "centerline": _rows(lane.centerline),
        "predecessors": list(lane.predecessors),
        "successors": list(lane.successors),
        "left_neighbors": list(lane.left_neighbors),
        "right_neighbors": list(lane.right_neighbors),
        "is_intersection": lane.is_intersection,
        "width_m": None if lane.width_m is None else _r(lane.width_m),
        "speed_limit_mps": None if lane.speed_limit_mps is None else _r(lane.speed_limit_mps),
    }


def _r(x: float) -> float:
    return round(float(x), 6)


def _rows(a: np.ndarray) -> list:
    out = np.round(np.asarray(a, dtype=np.float64), 6).tolist()
    return out
