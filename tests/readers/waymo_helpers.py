"""Shared pieces of the Waymo reader tests: the recorded fixture files, the error helper and a hand-built
Scenario (protobuf messages made here, so no recorded data is needed)."""

from __future__ import annotations

from pathlib import Path

import pytest

from densetnt_rt.errors import InputError
from densetnt_rt.readers.waymo import Dropped, read_file
from densetnt_rt.readers.waymo.proto import Scenario
from densetnt_rt.readers.waymo.tfrecord import write_records

FILE_637 = "637f20cafde22ff8.tfrecord"
FILE_W0 = "eb4b91b10ca94ff2_w0.tfrecord"
FILE_W1 = "eb4b91b10ca94ff2_w1.tfrecord"
# Per-kind map feature counts as stored in the protos.
FEATURES_637 = {"lane": 199, "road_line": 59, "road_edge": 28, "stop_sign": 8, "crosswalk": 4, "speed_bump": 3}
FEATURES_EB4B = {
    "lane": 107,
    "road_line": 53,
    "road_edge": 33,
    "driveway": 9,
    "crosswalk": 5,
    "speed_bump": 1,
    "stop_sign": 1,
}


def one_scene(path: Path) -> tuple:
    dropped = Dropped()
    scenes = list(read_file(path, dropped))
    assert len(scenes) == 1
    return scenes[0], dropped


def read_error(path: Path) -> InputError:
    with pytest.raises(InputError) as info:
        list(read_file(path))
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path) + ": ")
    return info.value


def add_state(track, valid: bool, x: float = 0.0, length: float = 4.0, width: float = 2.0) -> None:
    track.states.add(
        center_x=x, center_y=-x, heading=0.5, velocity_x=1.5, velocity_y=-0.5, length=length, width=width, valid=valid
    )


def add_points(msg, *xy: tuple[float, float]) -> None:
    for x, y in xy:
        msg.add(x=x, y=y, z=9.0)


def hand_built_scenario() -> Scenario:
    s = Scenario(scenario_id="hand", current_time_index=1, sdc_track_index=0, timestamps_seconds=[0, 0.1, 0.2, 0.3])
    a = s.tracks.add(id=7, object_type=1)
    for t, length in enumerate((4.0, 4.2, 5.0, 5.0)):
        add_state(a, True, x=float(t), length=length)
    b = s.tracks.add(id=8, object_type=0)  # UNSET, never a positive size
    add_state(b, False, x=5.0)
    add_state(b, True, x=1.0, length=0.0)
    add_state(b, False, x=5.0)
    add_state(b, False, x=5.0)
    c = s.tracks.add(id=9, object_type=2)  # only a future state has a size
    for t in range(4):
        add_state(c, t == 3, x=2.0, length=0.5, width=0.4)
    s.tracks_to_predict.add(track_index=0)
    s.tracks_to_predict.add(track_index=1)
    f = s.map_features.add(id=100)
    f.lane.type, f.lane.speed_limit_mph = 3, 10.0
    add_points(f.lane.polyline, (0, 0), (1, 0), (2, 0))
    f.lane.entry_lanes.extend([101])
    f.lane.exit_lanes.extend([102, 999])
    f.lane.left_neighbors.add(feature_id=101)
    f.lane.right_neighbors.add(feature_id=102)
    add_points(s.map_features.add(id=101).lane.polyline, (5, 5))
    f = s.map_features.add(id=102)
    f.lane.type = 1
    add_points(f.lane.polyline, (2, 0), (3, 0))
    f = s.map_features.add(id=200)
    f.road_line.type = 7
    add_points(f.road_line.polyline, (0, 1), (3, 1))
    add_points(s.map_features.add(id=201).road_edge.polyline, (0, 2))
    add_points(s.map_features.add(id=300).crosswalk.polygon, (0, 0), (1, 0), (1, 1), (0, 1), (0, 0))
    add_points(s.map_features.add(id=301).driveway.polygon, (0, 0), (1, 0))
    f = s.map_features.add(id=400)
    f.stop_sign.lane.extend([100, 555])
    f.stop_sign.position.x, f.stop_sign.position.y = 1.0, 2.0
    s.map_features.add(id=401).stop_sign.lane.extend([100])
    add_points(s.map_features.add(id=500).speed_bump.polygon, (0, 0), (1, 0), (1, 1))
    s.map_features.add(id=600)
    s.dynamic_map_states.add().lane_states.add(lane=100, state=6)
    signal = s.dynamic_map_states.add().lane_states.add(lane=100, state=8)
    signal.stop_point.x, signal.stop_point.y = 3.0, 4.0
    return s


def convert_scenario(tmp_path: Path, scenario: Scenario) -> tuple:
    path = tmp_path / "hand.tfrecord"
    write_records(path, [scenario.SerializeToString()])
    return one_scene(path)


def convert_error(tmp_path: Path, scenario) -> InputError:
    path = tmp_path / "bad.tfrecord"
    write_records(path, [scenario.SerializeToString()])
    return read_error(path)
