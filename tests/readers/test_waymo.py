"""Waymo reader on the recorded scenes: the Scenario proto's contents, conversion to scenes, round trips
through the scene format and its validation."""

from __future__ import annotations

import collections
from pathlib import Path

import numpy as np
import pytest

from densetnt_rt.readers.waymo.proto import parse_scenario
from densetnt_rt.readers.waymo.scenario import SIGNAL_NAMES
from densetnt_rt.readers.waymo.tfrecord import iter_records
from densetnt_rt.scene.io import load_scene, save_scene, scene_from_dict, scene_to_dict
from densetnt_rt.scene.model import SIGNAL_STATES
from tests.readers.waymo_helpers import (
    FEATURES_637,
    FEATURES_EB4B,
    FILE_637,
    FILE_W0,
    FILE_W1,
    one_scene,
)

MAP_FIELDS = ("lanes", "road_lines", "road_edges", "crosswalks", "driveways", "stop_signs")


# --- the proto and conversion of the real scenes ------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "expected"), [(FILE_637, FEATURES_637), (FILE_W0, FEATURES_EB4B), (FILE_W1, FEATURES_EB4B)]
)
def test_proto_counts(waymo_dir: Path, name: str, expected: dict[str, int]) -> None:
    (data,) = list(iter_records(waymo_dir / name))
    scenario = parse_scenario(data, name, 0)
    kinds = collections.Counter(f.WhichOneof("feature_data") for f in scenario.map_features)
    assert dict(kinds) == expected
    assert len(scenario.map_features) == (301 if name == FILE_637 else 209)
    assert len(scenario.timestamps_seconds) == 91 and scenario.current_time_index == 10


def test_scene_637f(waymo_dir: Path) -> None:
    scene, dropped = one_scene(waymo_dir / FILE_637)
    assert (scene.scenario_id, scene.source, scene.dt_s, scene.current_index, scene.num_steps) == (
        "637f20cafde22ff8",
        "waymo",
        0.1,
        10,
        91,
    )
    assert len(scene.tracks) == 83 and scene.sdc == "2406"
    assert collections.Counter(t.type for t in scene.tracks) == {"vehicle": 70, "pedestrian": 10, "cyclist": 3}
    assert scene.targets == ("2320", "1676", "1675")
    assert [scene.track(t).type for t in scene.targets] == ["pedestrian", "vehicle", "vehicle"]
    assert sum(int(t.valid.sum()) for t in scene.tracks) == 4596
    car = scene.track("1676")
    np.testing.assert_allclose(
        car.states[10],
        [-7828.3359375, -6726.958984375, 0.014262214303016663, 14.6826171875, 0.46875, 1.0],
        rtol=0,
        atol=1e-9,
    )
    assert (car.length_m, car.width_m) == pytest.approx((5.471769571304321, 2.284053683280945))
    invalid = ~np.concatenate([t.valid for t in scene.tracks])
    assert not np.concatenate([t.states for t in scene.tracks])[invalid].any()  # invalid rows are all zeros
    m = scene.map
    counts = tuple(len(getattr(m, k)) for k in MAP_FIELDS)
    assert counts == (198, 58, 28, 4, 0, 8)
    assert (dropped.speed_bumps, dropped.lanes_under_2_points, dropped.road_lines_under_2_points) == (3, 1, 1)
    assert dropped.describe() == (
        "3 speed_bumps, 1 lanes_under_2_points, 1 road_lines_under_2_points, 1 dangling_lane_references"
    )
    lane = next(lane for lane in m.lanes if lane.id == "154")
    assert (lane.predecessors, lane.successors, lane.right_neighbors) == ((), ("158",), ("169", "159"))
    assert lane.speed_limit_mps == pytest.approx(15 * 0.44704)
    assert sum(lane.type == "bike" for lane in m.lanes) == 1 and sum(lane.is_intersection for lane in m.lanes) == 42
    assert {p.type for p in m.road_lines} == {"broken_single_white", "solid_single_white", "solid_single_yellow"}
    assert {p.type for p in m.road_edges} == {"road_edge_boundary", "road_edge_median"}
    assert m.stop_signs[0].id == "594" and m.stop_signs[0].lanes == ("213", "212", "211", "210")
    states = [(s.lane, s.state) for s in scene.signals]
    assert states == [
        ("431", "unknown"),
        ("432", "unknown"),
        ("443", "stop"),
        ("445", "stop"),
        ("446", "unknown"),
        ("447", "unknown"),
        ("448", "stop"),
        ("449", "stop"),
        ("450", "unknown"),
        ("455", "arrow_stop"),
        ("456", "arrow_stop"),
        ("457", "unknown"),
    ]
    np.testing.assert_allclose(scene.signals[2].stop_point, [-7798.494561494621, -6686.846577864206])


@pytest.mark.parametrize(
    ("name", "tracks", "targets", "signal"),
    [(FILE_W0, 37, ("11", "5", "4", "17"), "stop"), (FILE_W1, 31, ("11", "4", "0", "1", "17", "2", "6", "33"), "go")],
)
def test_scene_eb4b(waymo_dir: Path, name: str, tracks: int, targets: tuple, signal: str) -> None:
    scene, dropped = one_scene(waymo_dir / name)
    assert (scene.scenario_id, scene.dt_s, scene.current_index, scene.sdc) == (Path(name).stem, 0.1, 10, "51")
    assert len(scene.tracks) == tracks and scene.targets == targets
    assert all(t.type == "vehicle" for t in scene.tracks)
    m = scene.map
    counts = tuple(len(getattr(m, k)) for k in MAP_FIELDS)
    assert counts == (102, 53, 33, 5, 9, 1)
    assert dropped.describe() == "1 speed_bumps, 5 lanes_under_2_points, 5 dangling_lane_references"
    assert [s.lane for s in scene.signals] == ["184", "185", "204", "259", "260", "261", "262"]
    assert scene.signals[0].state == signal


@pytest.mark.parametrize("name", [FILE_637, FILE_W0, FILE_W1])
def test_round_trip_and_validation(waymo_dir: Path, tmp_path: Path, name: str) -> None:
    scene, _ = one_scene(waymo_dir / name)
    doc = scene_to_dict(scene)
    scene_from_dict(doc)  # passes the scene format's validation
    lanes = {lane.id for lane in scene.map.lanes}
    assert all(
        set(lane.predecessors + lane.successors + lane.left_neighbors + lane.right_neighbors) <= lanes
        for lane in scene.map.lanes
    )
    path = tmp_path / "scene.json.gz"
    save_scene(scene, path)
    assert scene_to_dict(load_scene(path)) == doc


def test_signal_names_are_scene_states() -> None:
    assert tuple(SIGNAL_NAMES[i] for i in range(9)) == SIGNAL_STATES
