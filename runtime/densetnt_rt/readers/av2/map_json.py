"""Reading an Argoverse 2 ``log_map_archive_<id>.json`` into :class:`MapData`.

- ``lane_segments`` -> lanes (a missing centreline is the mean of the boundaries resampled by arc length,
  width is the median boundary gap) and one road line per lane boundary, typed by its painted mark
  (``dashed_white``, ``none``, ...); a boundary shared by two neighbouring lanes is emitted once.
- ``drivable_areas`` -> drivable-area polygons, and the same outlines as closed ``boundary`` road edges
  (AV2 lane boundaries of mark ``NONE`` are not reliably road edges; drivable-area outlines are).
- ``pedestrian_crossings`` -> crosswalk polygons (edge1 followed by edge2 reversed).

Map ids stay strings. Lane references to lanes outside the archive (AV2 crops the map around the
scenario) are dropped so every id a lane names is a lane of the map. AV2 has no stop signs or signals.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any, Final

import numpy as np

from densetnt_rt.jsonfile import read_json
from densetnt_rt.readers.av2.lane_geometry import boundary_centerlines_and_widths, orientation_free_key
from densetnt_rt.scene.model import Lane, MapData, Polygon, Polyline
from densetnt_rt.scene.validate import Fields

LANE_TYPES: Final = {"VEHICLE": "vehicle", "BIKE": "bike", "BUS": "bus"}
ROAD_EDGE_TYPE: Final = "boundary"
MAP_KEYS: Final = ("lane_segments", "drivable_areas", "pedestrian_crossings")


def read_map(path: Path) -> MapData:
    """Read and check one AV2 map archive; every problem is an InputError naming ``path`` and the field."""
    doc = read_json(path, "map file")
    return map_from_dict(doc, str(path))


def map_from_dict(doc: Any, name: str = "<map>") -> MapData:
    """Build :class:`MapData` from a parsed AV2 map archive."""
    f = Fields(name, doc, "")
    groups = {key: _keyed_objects(f, key) for key in MAP_KEYS}
    lane_fs = groups["lane_segments"]
    lefts = [_points(x, "left_lane_boundary", 2) for x in lane_fs]
    rights = [_points(x, "right_lane_boundary", 2) for x in lane_fs]
    centerlines, widths_m = boundary_centerlines_and_widths(lefts, rights)
    lanes = [_lane(x, centerlines[i], float(widths_m[i])) for i, x in enumerate(lane_fs)]
    lines = [line for x, left, right in zip(lane_fs, lefts, rights) for line in _boundary_lines(x, left, right)]
    areas = [_drivable_area(x) for x in groups["drivable_areas"]]
    return MapData(
        lanes=_drop_dangling(lanes),
        road_lines=_dedupe(lines),
        road_edges=tuple(Polyline(a.id, np.vstack([a.points, a.points[:1]]), ROAD_EDGE_TYPE) for a in areas),
        crosswalks=tuple(_crosswalk(x) for x in groups["pedestrian_crossings"]),
        drivable_areas=tuple(areas),
    )


def _keyed_objects(f: Fields, key: str) -> list[Fields]:
    """The members of an object keyed by element id, each checked to carry the same ``id``."""
    v = f.raw(key)
    if not isinstance(v, dict):
        f.fail(key, f"expected an object keyed by element id, got {_kind(v)}")
    out = []
    for k, item in v.items():
        item_f = Fields(f.name, item, f.path(f"{key}.{k}"))
        if _id(item_f, "id") != str(k):
            item_f.fail("id", f"{item_f.raw('id')!r} does not match its key {k!r}")
        out.append(item_f)
    return out


def _kind(v: Any) -> str:
    names = {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null"}
    return names.get(type(v), "a number" if isinstance(v, (int, float)) else type(v).__name__)


def _id(f: Fields, key: str) -> str:
    v = f.raw(key)
    if isinstance(v, bool) or not isinstance(v, (int, str)) or v == "":
        f.fail(key, f"expected an integer or non-empty string id, got {v!r}")
    return str(v)


def _optional_id(f: Fields, key: str) -> str | None:
    return None if f.raw(key, None) is None else _id(f, key)


def _id_list(f: Fields, key: str) -> tuple[str, ...]:
    v = f.raw(key)
    if not isinstance(v, list):
        f.fail(key, f"expected a list of ids, got {_kind(v)}")
    return tuple(_id(Fields(f.name, {"id": x}, f.path(f"{key}[{i}]")), "id") for i, x in enumerate(v))


def _points(f: Fields, key: str, min_points: int) -> np.ndarray:
    """(P, 2) float64 from a list of ``{x, y, z}`` objects (z ignored)."""
    v = f.raw(key)
    if not isinstance(v, list):
        f.fail(key, f"expected a list of points, got {_kind(v)}")
    try:
        xy = [(p["x"], p["y"]) for p in v]
        ok = all(type(x) in (int, float) and type(y) in (int, float) for x, y in xy)
    except (TypeError, KeyError, IndexError):
        ok = False
    if not ok:
        for i, p in enumerate(v):
            point = Fields(f.name, p, f.path(f"{key}[{i}]"))
            point.number("x")
            point.number("y")
    arr = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    finite = np.isfinite(arr)
    if not finite.all():
        i, c = (int(k) for k in np.argwhere(~finite)[0])
        f.fail(f"{key}[{i}].{'xy'[c]}", f"expected a finite number, got {arr[i, c]}")
    if arr.shape[0] < min_points:
        f.fail(key, f"expected at least {min_points} points, got {arr.shape[0]}")
    return arr


def _lane(f: Fields, boundary_centerline: np.ndarray, width_m: float) -> Lane:
    """The lane; ``boundary_centerline`` (from the boundaries) is used when the archive has no centreline."""
    lane_type = f.str("lane_type")
    if lane_type not in LANE_TYPES:
        f.fail("lane_type", f"unknown lane type {lane_type!r} (expected one of {', '.join(LANE_TYPES)})")
    has_centerline = f.raw("centerline", None) is not None
    left_id, right_id = _optional_id(f, "left_neighbor_id"), _optional_id(f, "right_neighbor_id")
    return Lane(
        id=_id(f, "id"),
        centerline=_points(f, "centerline", 2) if has_centerline else boundary_centerline,
        type=LANE_TYPES[lane_type],
        predecessors=_id_list(f, "predecessors"),
        successors=_id_list(f, "successors"),
        left_neighbors=() if left_id is None else (left_id,),
        right_neighbors=() if right_id is None else (right_id,),
        is_intersection=f.bool("is_intersection"),
        width_m=width_m if width_m > 0 else None,
    )


def _boundary_lines(f: Fields, left: np.ndarray, right: np.ndarray) -> tuple[Polyline, Polyline]:
    """The lane's two boundaries as road lines typed by their lowercase AV2 mark type."""
    lane_id = _id(f, "id")
    return (
        Polyline(f"{lane_id}_left", left, f.str("left_lane_mark_type").lower()),
        Polyline(f"{lane_id}_right", right, f.str("right_lane_mark_type").lower()),
    )


def _drop_dangling(lanes: list[Lane]) -> tuple[Lane, ...]:
    ids = {lane.id for lane in lanes}

    def keep(refs: tuple[str, ...]) -> tuple[str, ...]:
        return tuple(r for r in refs if r in ids)

    return tuple(
        replace(
            x,
            predecessors=keep(x.predecessors),
            successors=keep(x.successors),
            left_neighbors=keep(x.left_neighbors),
            right_neighbors=keep(x.right_neighbors),
        )
        for x in lanes
    )


def _dedupe(lines: list[Polyline]) -> tuple[Polyline, ...]:
    """The lines without repeats of the same points (in either direction) and the same type."""
    seen: set[tuple[bytes, str]] = set()
    out = []
    for line in lines:
        key = (orientation_free_key(line.points), line.type)
        if key not in seen:
            seen.add(key)
            out.append(line)
    return tuple(out)


def _drivable_area(f: Fields) -> Polygon:
    ring = _points(f, "area_boundary", 3)
    if ring.shape[0] > 3 and np.array_equal(ring[0], ring[-1]):
        ring = ring[:-1]
    return Polygon(_id(f, "id"), ring)


def _crosswalk(f: Fields) -> Polygon:
    edge1 = _points(f, "edge1", 2)
    edge2 = _points(f, "edge2", 2)
    return Polygon(_id(f, "id"), np.vstack([edge1, edge2[::-1]]))
