"""Waymo reader on hand-built Scenario protos: every converted field, junction crossing lanes, and the
one-line error that names the field of each kind of invalid scenario."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from densetnt_rt.readers.waymo import Dropped
from densetnt_rt.readers.waymo.junctions import crossing_lanes
from densetnt_rt.readers.waymo.proto import RAW_CLASSES, Scenario
from densetnt_rt.readers.waymo.tfrecord import write_records
from densetnt_rt.scene.io import scene_from_dict, scene_to_dict
from tests.readers.waymo_helpers import (
    convert_error,
    convert_scenario,
    hand_built_scenario,
    read_error,
)


def test_hand_built_scenario(tmp_path: Path) -> None:
    scene, dropped = convert_scenario(tmp_path, hand_built_scenario())
    assert (scene.dt_s, scene.current_index, scene.targets, scene.sdc) == (0.1, 1, ("7", "8"), "7")
    a, b, c = scene.tracks
    assert (a.type, a.length_m, a.width_m) == ("vehicle", pytest.approx(4.1), pytest.approx(2.0))  # observed median
    assert (b.type, b.length_m, b.width_m) == ("other", 1.0, 1.0)  # per-type default
    assert (c.type, c.length_m, c.width_m) == ("pedestrian", pytest.approx(0.5), pytest.approx(0.4))
    np.testing.assert_allclose(a.states[2], [2.0, -2.0, 0.5, 1.5, -0.5, 1.0])
    assert not b.states[[0, 2, 3]].any() and b.states[1, 5] == 1.0
    lanes = {lane.id: lane for lane in scene.map.lanes}
    assert sorted(lanes) == ["100", "102"]
    bike = lanes["100"]
    assert (bike.type, bike.predecessors, bike.successors, bike.left_neighbors, bike.right_neighbors) == (
        "bike",
        (),
        ("102",),
        (),
        ("102",),
    )
    assert bike.speed_limit_mps == pytest.approx(4.4704) and lanes["102"].type == "vehicle"
    assert not bike.is_intersection and bike.width_m is None
    np.testing.assert_array_equal(bike.centerline, [[0, 0], [1, 0], [2, 0]])
    assert [(p.id, p.type) for p in scene.map.road_lines] == [("200", "solid_double_yellow")]
    assert scene.map.road_edges == () and [p.id for p in scene.map.driveways] == []
    np.testing.assert_array_equal(scene.map.crosswalks[0].points, [[0, 0], [1, 0], [1, 1], [0, 1]])
    (stop,) = scene.map.stop_signs
    assert stop.id == "400" and stop.lanes == ("100",)
    np.testing.assert_array_equal(stop.position, [1.0, 2.0])
    (signal,) = scene.signals
    assert (signal.lane, signal.state) == ("100", "flashing_caution")
    np.testing.assert_array_equal(signal.stop_point, [3.0, 4.0])
    assert dropped == Dropped(
        speed_bumps=1,
        lanes_under_2_points=1,
        road_edges_under_2_points=1,
        driveways_under_3_points=1,
        stop_signs_without_position=1,
        empty_map_features=1,
        dangling_lane_references=4,
        tracks_with_default_size=1,
    )
    scene_from_dict(scene_to_dict(scene))


def _invalid_target(s: Scenario) -> None:
    s.tracks_to_predict[1].track_index = 2


def _short_track(s: Scenario) -> None:
    del s.tracks[2].states[3]


def _nan_state(s: Scenario) -> None:
    s.tracks[0].states[3].center_x = float("nan")


def _no_targets(s: Scenario) -> None:
    del s.tracks_to_predict[:]


def _bad_sdc(s: Scenario) -> None:
    s.sdc_track_index = 3


def _one_timestamp(s: Scenario) -> None:
    del s.timestamps_seconds[1:]


@pytest.mark.parametrize(
    ("mutate", "field", "reason"),
    [
        (_invalid_target, "record 0: tracks_to_predict[1]", "track 9 has no valid state at current_index 1"),
        (_short_track, "record 0: tracks[2].states", "3 states but 4 timestamps"),
        (_nan_state, "record 0: tracks[0].states[3]", "non-finite position, heading or velocity in a valid state"),
        (_no_targets, "record 0: tracks_to_predict", "empty: a scene needs at least one target"),
        (_bad_sdc, "record 0: sdc_track_index", "3 is not a track index (0..2)"),
        (_one_timestamp, "record 0: timestamps_seconds", "need at least 2 timestamps to derive dt_s, got 1"),
    ],
)
def test_invalid_scenarios(tmp_path: Path, mutate, field: str, reason: str) -> None:
    s = hand_built_scenario()
    mutate(s)
    path = tmp_path / "bad.tfrecord"
    write_records(path, [s.SerializeToString()])
    e = read_error(path)
    assert (e.field, e.reason) == (field, reason)


def test_crossing_lanes() -> None:
    lanes = [
        np.array([[0.0, 0.0], [5.0, 5.0], [10.0, 10.0]]),  # crosses the next one at (5, 5)
        np.array([[0.0, 10.0], [10.0, 0.0]]),
        np.array([[10.0, 10.0], [20.0, 10.0]]),  # continues the first: meets it end to end
        np.array([[0.0, 0.0], [10.0, -10.0]]),  # forks from the first's start
        np.array([[-50.0, 50.0], [50.0, 50.0]]),  # one 100 m segment (split into grid-sized pieces)
        np.array([[30.0, 45.0], [30.0, 55.0]]),  # crosses it at (30, 50)
        np.array([[0.0, 49.8], [0.0, 40.0]]),  # ends 0.2 m from it: a join, not a crossing
    ]
    assert crossing_lanes(lanes).tolist() == [True, True, False, False, True, True, False]
    assert crossing_lanes(lanes[2:4]).tolist() == [False, False]


def test_corrupt_point_and_state_name_the_feature(tmp_path: Path) -> None:
    s = RAW_CLASSES["Scenario"].FromString(hand_built_scenario().SerializeToString())
    s.map_features[2].lane.polyline.append(b"\x09\x01")
    e = convert_error(tmp_path, s)
    assert (e.field, e.reason) == ("record 0: map_features[2].lane", "corrupt point (not a valid MapPoint)")
    s = RAW_CLASSES["Scenario"].FromString(hand_built_scenario().SerializeToString())
    s.tracks[1].states[2] = b"\x11\x00"
    e = convert_error(tmp_path, s)
    assert (e.field, e.reason) == ("record 0: tracks[1].states[2]", "corrupt state (not a valid ObjectState)")
