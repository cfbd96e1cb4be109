"""Waymo ``map_features`` (of a ``ScenarioRaw``) -> :class:`~densetnt_rt.scene.model.MapData`.

- Lanes: FREEWAY, SURFACE_STREET and UNDEFINED -> ``"vehicle"``, BIKE_LANE -> ``"bike"``; ``entry_lanes`` ->
  predecessors, ``exit_lanes`` -> successors, the neighbours' ``feature_id``s; ``is_intersection`` from
  :func:`~densetnt_rt.readers.waymo.junctions.crossing_lanes` (Waymo has no such flag); ``speed_limit_mph``
  converted to m/s, 0 -> None; no width. Lane references (of lanes and stop signs) to ids that are not lanes
  of the converted map (outside the recorded area, or dropped) are removed and counted.
- Road lines and edges keep their type name lowercased without ``TYPE_`` (``"solid_double_yellow"``,
  ``"road_edge_boundary"``); crosswalks and driveways become polygons (a closing point equal to the first is
  removed); stop signs keep their position and lanes. All ids are the feature ids as strings; z is dropped.
- Left out and counted in :class:`~densetnt_rt.readers.waymo.dropped.Dropped`: speed bumps (not in the scene
  format), lines with < 2 points, polygons with < 3 points, stop signs without a position, empty features.
"""

from __future__ import annotations

from itertools import chain
from typing import Any, Final

import numpy as np

from densetnt_rt.readers.waymo.dropped import Dropped
from densetnt_rt.readers.waymo.junctions import crossing_lanes
from densetnt_rt.readers.waymo.proto import CLASSES, Where, enum_names
from densetnt_rt.readers.waymo.wire import BadRecord, decode_records
from densetnt_rt.scene.model import Lane, MapData, Polygon, Polyline, StopSign

MPH_TO_MPS: Final = 0.44704
LANE_TYPES: Final = {0: "vehicle", 1: "vehicle", 2: "vehicle", 3: "bike"}
ROAD_LINE_TYPES: Final = {k: v.removeprefix("TYPE_").lower() for k, v in enum_names("RoadLine.RoadLineType").items()}
ROAD_EDGE_TYPES: Final = {k: v.removeprefix("TYPE_").lower() for k, v in enum_names("RoadEdge.RoadEdgeType").items()}
# Feature kind -> (field holding its points, minimum points, Dropped counter for fewer).
GEOMETRY: Final = {
    "lane": ("polyline", 2, "lanes_under_2_points"),
    "road_line": ("polyline", 2, "road_lines_under_2_points"),
    "road_edge": ("polyline", 2, "road_edges_under_2_points"),
    "crosswalk": ("polygon", 3, "crosswalks_under_3_points"),
    "driveway": ("polygon", 3, "driveways_under_3_points"),
}


def convert_map(scenario: Any, w: Where, dropped: Dropped) -> MapData:
    """The map of one ``ScenarioRaw``; non-finite or corrupt points raise InputError naming the feature."""
    features: list[tuple[int, str, str, Any]] = []  # (index in map_features, kind, id, feature message)
    stops: list[tuple[int, str, Any]] = []
    for i, f in enumerate(scenario.map_features):
        kind = f.WhichOneof("feature_data")
        if kind in GEOMETRY:
            features.append((i, kind, str(f.id), getattr(f, kind)))
        elif kind == "stop_sign":
            if f.stop_sign.HasField("position"):
                stops.append((i, str(f.id), f.stop_sign))
            else:
                dropped.count("stop_signs_without_position")
        elif kind == "speed_bump":
            dropped.count("speed_bumps")
        else:
            dropped.count("empty_map_features")
    points = _points(features, w)
    by_kind: dict[str, list[tuple[str, Any, np.ndarray]]] = {kind: [] for kind in GEOMETRY}
    for (_, kind, fid, msg), pts in zip(features, points, strict=True):
        if GEOMETRY[kind][0] == "polygon" and len(pts) > 3 and np.array_equal(pts[0], pts[-1]):
            pts = pts[:-1]
        if len(pts) >= GEOMETRY[kind][1]:
            by_kind[kind].append((fid, msg, pts))
        else:
            dropped.count(GEOMETRY[kind][2])
    lane_ids = {fid for fid, _, _ in by_kind["lane"]}
    lines, edges = by_kind["road_line"], by_kind["road_edge"]
    return MapData(
        lanes=_lanes(by_kind["lane"], lane_ids, dropped),
        road_lines=tuple(Polyline(fid, pts, ROAD_LINE_TYPES.get(m.type, "unknown")) for fid, m, pts in lines),
        road_edges=tuple(Polyline(fid, pts, ROAD_EDGE_TYPES.get(m.type, "unknown")) for fid, m, pts in edges),
        crosswalks=tuple(Polygon(fid, pts) for fid, _, pts in by_kind["crosswalk"]),
        driveways=tuple(Polygon(fid, pts) for fid, _, pts in by_kind["driveway"]),
        stop_signs=tuple(_stop_sign(i, fid, s, lane_ids, w, dropped) for i, fid, s in stops),
    )


def _points(features: list[tuple[int, str, str, Any]], w: Where) -> list[np.ndarray]:
    """(P, 2) float64 x, y of each feature's points, all decoded in one batch."""
    lists = [getattr(msg, GEOMETRY[kind][0]) for _, kind, _, msg in features]
    counts = np.array([len(p) for p in lists], dtype=np.int64)
    owner = np.repeat(np.arange(len(lists)), counts)  # (sum P,) index into features
    try:
        xy = decode_records(list(chain.from_iterable(lists)), CLASSES["MapPoint"], ("x", "y"))
    except BadRecord as e:
        i, kind = features[owner[e.index]][:2]
        w.fail(f"map_features[{i}].{kind}", "corrupt point (not a valid MapPoint)")
    bad = ~np.isfinite(xy).all(axis=1)
    if bad.any():
        i, kind = features[owner[np.argmax(bad)]][:2]
        w.fail(f"map_features[{i}].{kind}", "non-finite map point")
    return np.split(xy, np.cumsum(counts)[:-1]) if len(lists) else []


def _refs(ids: Any, known: set[str], dropped: Dropped) -> tuple[str, ...]:
    """The ids among ``ids`` (ints) that are lanes of the map, as strings; the rest are counted."""
    refs = tuple(map(str, ids))
    if known.issuperset(refs):
        return refs
    kept = tuple(r for r in refs if r in known)
    dropped.count("dangling_lane_references", len(refs) - len(kept))
    return kept


def _lanes(lanes: list[tuple[str, Any, np.ndarray]], known: set[str], dropped: Dropped) -> tuple[Lane, ...]:
    crossing = crossing_lanes([pts for _, _, pts in lanes])
    out = []
    for (fid, lane, pts), in_junction in zip(lanes, crossing, strict=True):
        speed = lane.speed_limit_mph * MPH_TO_MPS
        out.append(
            Lane(
                id=fid,
                centerline=pts,
                type=LANE_TYPES.get(lane.type, "vehicle"),
                predecessors=_refs(lane.entry_lanes, known, dropped),
                successors=_refs(lane.exit_lanes, known, dropped),
                left_neighbors=_refs((n.feature_id for n in lane.left_neighbors), known, dropped),
                right_neighbors=_refs((n.feature_id for n in lane.right_neighbors), known, dropped),
                is_intersection=bool(in_junction),
                width_m=None,
                speed_limit_mps=speed if speed > 0 and np.isfinite(speed) else None,
            )
        )
    return tuple(out)


def _stop_sign(index: int, fid: str, sign: Any, known: set[str], w: Where, dropped: Dropped) -> StopSign:
    position = np.array([sign.position.x, sign.position.y], dtype=np.float64)
    if not np.isfinite(position).all():
        w.fail(f"map_features[{index}].stop_sign.position", "non-finite map point")
    return StopSign(id=fid, position=position, lanes=_refs(sign.lane, known, dropped))
