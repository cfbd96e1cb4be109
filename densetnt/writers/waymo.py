"""Scenes -> Waymo Open Motion ``Scenario`` protos and TFRecord files (what the Waymo reader reads back).

The inverse of :mod:`densetnt_rt.readers.waymo.scenario` for what the Waymo format can hold:

- ``timestamps_seconds`` are ``t * dt_s``; ``current_time_index`` is ``current_index``.
- Tracks keep their id when it is a decimal int32 (the synthetic world's are), else take their index; the type
  maps to ``TYPE_VEHICLE`` / ``PEDESTRIAN`` / ``CYCLIST`` / ``OTHER``; every valid state carries the track's
  length and width (height 1.5 m, z 0). ``targets`` become ``tracks_to_predict``, ``sdc`` ``sdc_track_index``.
- Map features keep decimal ids (others get fresh ids above the largest); lanes of type ``"bike"`` are
  ``TYPE_BIKE_LANE``, the others ``TYPE_SURFACE_STREET``; speed limits in mph; road line and edge types by name.
- Left out, as Waymo files do not carry them: lane widths, junction flags (the reader derives them from lane
  crossings), drivable areas. The current signal states are written for every step (the scene knows only those).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from typing import Any, Final

from densetnt_rt.readers.waymo.map_features import MPH_TO_MPS, ROAD_EDGE_TYPES, ROAD_LINE_TYPES
from densetnt_rt.readers.waymo.proto import Scenario, enum_names
from densetnt_rt.readers.waymo.tfrecord import write_records
from densetnt_rt.scene.model import HEADING, VALID, VX, VY, MapData, Scene, X, Y

OBJECT_TYPE_NUMBERS: Final = {"vehicle": 1, "pedestrian": 2, "cyclist": 3, "other": 4}
LANE_TYPE_NUMBERS: Final = {"vehicle": 2, "bus": 2, "bike": 3}
LINE_TYPE_NUMBERS: Final = {name: number for number, name in ROAD_LINE_TYPES.items()}
EDGE_TYPE_NUMBERS: Final = {name: number for number, name in ROAD_EDGE_TYPES.items()}
SIGNAL_NUMBERS: Final = {
    name.removeprefix("LANE_STATE_").lower(): n for n, name in enum_names("TrafficSignalLaneState.State").items()
}
INT32_MAX: Final = 2**31 - 1
HEIGHT_M: Final = 1.5


class _Ids:
    """String ids -> protobuf integer ids: decimal ids as they are, the others numbered above the largest."""

    def __init__(self, ids: Iterable[str], limit: int) -> None:
        ids = list(ids)
        decimal = [int(i) for i in ids if i.isdecimal() and int(i) <= limit]
        self.next = max(decimal, default=-1) + 1
        self.map: dict[str, int] = {}
        for i in ids:
            if i in self.map:
                continue
            if i.isdecimal() and int(i) <= limit:
                self.map[i] = int(i)
            else:
                self.map[i] = self.next
                self.next += 1

    def __getitem__(self, key: str) -> int:
        return self.map[key]

    def get(self, key: str) -> int | None:
        return self.map.get(key)


def scene_to_scenario(scene: Scene) -> Any:
    """The ``Scenario`` message of ``scene`` (see the module docstring for what it keeps)."""
    s = Scenario(
        scenario_id=scene.scenario_id,
        current_time_index=scene.current_index,
        timestamps_seconds=[round(t * scene.dt_s, 6) for t in range(scene.num_steps)],
    )
    track_ids = _Ids([t.id for t in scene.tracks], INT32_MAX)
    for track in scene.tracks:
        _add_track(s, track, track_ids[track.id])
    index = scene.track_index()
    for tid in scene.targets:
        s.tracks_to_predict.add(track_index=index[tid])
    if scene.sdc is not None:
        s.sdc_track_index = index[scene.sdc]
    map_ids = _Ids(_map_ids(scene.map), 2**63 - 1)
    _add_map(s, scene.map, map_ids)
    for _ in range(scene.num_steps):
        step = s.dynamic_map_states.add()
        for sig in scene.signals:
            lane = map_ids.get(sig.lane)
            if lane is None:
                continue
            st = step.lane_states.add(lane=lane, state=SIGNAL_NUMBERS.get(sig.state, 0))
            if sig.stop_point is not None:
                st.stop_point.x, st.stop_point.y = float(sig.stop_point[0]), float(sig.stop_point[1])
    return s


def _add_track(s: Any, track: Any, track_id: int) -> None:
    msg = s.tracks.add(id=track_id, object_type=OBJECT_TYPE_NUMBERS.get(track.type, 4))
    for row in track.states:
        if row[VALID] > 0.5:
            msg.states.add(
                center_x=float(row[X]),
                center_y=float(row[Y]),
                heading=float(row[HEADING]),
                velocity_x=float(row[VX]),
                velocity_y=float(row[VY]),
                length=track.length_m,
                width=track.width_m,
                height=HEIGHT_M,
                valid=True,
            )
        else:
            msg.states.add(valid=False)


def _map_ids(m: MapData) -> Iterator[str]:
    for group in (m.lanes, m.road_lines, m.road_edges, m.stop_signs, m.crosswalks, m.driveways):
        for feature in group:
            yield feature.id


def _points(field: Any, points: Any) -> None:
    for x, y in points:
        field.add(x=float(x), y=float(y), z=0.0)


def _add_map(s: Any, m: MapData, ids: _Ids) -> None:
    for lane in m.lanes:
        f = s.map_features.add(id=ids[lane.id])
        f.lane.type = LANE_TYPE_NUMBERS.get(lane.type, 2)
        if lane.speed_limit_mps:
            f.lane.speed_limit_mph = lane.speed_limit_mps / MPH_TO_MPS
        _points(f.lane.polyline, lane.centerline)
        f.lane.entry_lanes.extend(ids[i] for i in lane.predecessors if ids.get(i) is not None)
        f.lane.exit_lanes.extend(ids[i] for i in lane.successors if ids.get(i) is not None)
        for n in lane.left_neighbors:
            if ids.get(n) is not None:
                f.lane.left_neighbors.add(feature_id=ids[n])
        for n in lane.right_neighbors:
            if ids.get(n) is not None:
                f.lane.right_neighbors.add(feature_id=ids[n])
    for line in m.road_lines:
        f = s.map_features.add(id=ids[line.id])
        f.road_line.type = LINE_TYPE_NUMBERS.get(line.type, 0)
        _points(f.road_line.polyline, line.points)
    for edge in m.road_edges:
        f = s.map_features.add(id=ids[edge.id])
        f.road_edge.type = EDGE_TYPE_NUMBERS.get(edge.type, 0)
        _points(f.road_edge.polyline, edge.points)
    for sign in m.stop_signs:
        f = s.map_features.add(id=ids[sign.id])
        f.stop_sign.lane.extend(ids[i] for i in sign.lanes if ids.get(i) is not None)
        f.stop_sign.position.x, f.stop_sign.position.y = float(sign.position[0]), float(sign.position[1])
    for poly in m.crosswalks:
        _points(s.map_features.add(id=ids[poly.id]).crosswalk.polygon, poly.points)
    for poly in m.driveways:
        _points(s.map_features.add(id=ids[poly.id]).driveway.polygon, poly.points)


def write_scenarios(path: str | os.PathLike[str], scenes: Iterable[Scene]) -> int:
    """Write ``scenes`` as one TFRecord file of serialized ``Scenario`` protos (atomically); returns the count."""
    n = 0

    def records() -> Iterator[bytes]:
        nonlocal n
        for scene in scenes:
            n += 1
            yield scene_to_scenario(scene).SerializeToString()

    write_records(path, records())
    return n
