"""Waymo reader: TFRecord framing and CRC32C, the Scenario proto, conversion to scenes on real and hand-built
scenarios, and clear one-line errors for corrupt files."""

from __future__ import annotations

import collections
import os
from pathlib import Path

import numpy as np
import pytest

from densetnt_rt.errors import InputError
from densetnt_rt.readers.waymo import Dropped, find_inputs, read_file
from densetnt_rt.readers.waymo.crc32c import crc32c, crc32c_numpy, crc32c_table, masked_crc32c
from densetnt_rt.readers.waymo.junctions import crossing_lanes
from densetnt_rt.readers.waymo.proto import CLASSES, RAW_CLASSES, Scenario, parse_scenario
from densetnt_rt.readers.waymo.scenario import SIGNAL_NAMES
from densetnt_rt.readers.waymo.tfrecord import encode_record, iter_records, write_records
from densetnt_rt.readers.waymo.wire import BadRecord, decode_records
from densetnt_rt.scene.io import load_scene, save_scene, scene_from_dict, scene_to_dict
from densetnt_rt.scene.model import SIGNAL_STATES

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


MAP_FIELDS = ("lanes", "road_lines", "road_edges", "crosswalks", "driveways", "stop_signs")


@pytest.fixture(scope="module")
def waymo_dir(shared_data: Path) -> Path:
    d = shared_data / "waymo"
    if not d.is_dir():
        pytest.skip(f"Waymo scenes not found at {d}")
    return d


def _one(path: Path) -> tuple:
    dropped = Dropped()
    scenes = list(read_file(path, dropped))
    assert len(scenes) == 1
    return scenes[0], dropped


# --- CRC32C ---------------------------------------------------------------------------------------------


def test_crc32c_known_vectors() -> None:
    for f in (crc32c, crc32c_numpy, crc32c_table):
        assert f(b"123456789") == 0xE3069283
        assert f(b"") == 0
        assert f(bytes(32)) == 0x8A9136AA  # RFC 3720 B.4: 32 bytes of zeros
        assert f(b"\xff" * 32) == 0x62A8AB43  # RFC 3720 B.4: 32 bytes of 0xff
    assert masked_crc32c(b"123456789") == 0xC78AB0E5
    assert masked_crc32c(b"") == 0xA282EAD8


SIZES = [1, 3, 4, 5, 4095, 4096, 4097, 10_007, 65_536, 300_001]


def _random_bytes(n: int) -> bytes:
    return np.random.default_rng(n).integers(0, 256, n, dtype=np.uint8).tobytes()


@pytest.mark.parametrize("n", SIZES)
def test_crc32c_numpy_matches_table(n: int) -> None:
    data = _random_bytes(n)
    assert crc32c_numpy(data) == crc32c_table(data)


def test_crc32c_numpy_matches_google_crc32c() -> None:
    google_crc32c = pytest.importorskip("google_crc32c")
    for n in SIZES:
        data = _random_bytes(n)
        assert crc32c_numpy(data) == google_crc32c.value(data) == crc32c(data)


# --- TFRecord framing -----------------------------------------------------------------------------------


def test_records_round_trip(tmp_path: Path) -> None:
    records = [b"", b"a", os.urandom(5000)]
    path = tmp_path / "x.tfrecord"
    write_records(path, records)
    assert list(iter_records(path)) == records
    assert path.stat().st_size == sum(16 + len(r) for r in records)
    assert encode_record(b"123456789")[-4:] == (0xC78AB0E5).to_bytes(4, "little")


def _error(path: Path) -> InputError:
    with pytest.raises(InputError) as info:
        list(read_file(path))
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path) + ": ")
    return info.value


@pytest.mark.parametrize(
    ("keep", "reason"),
    [
        (5, "truncated: expected 12 header bytes at offset 0, got 5"),
        (12 + 100, "truncated: expected 952947 data bytes and a 4-byte CRC at offset 12, got 100 bytes"),
        (952963 - 2, "truncated: expected 952947 data bytes and a 4-byte CRC at offset 12, got 952949 bytes"),
    ],
)
def test_truncated_file(waymo_dir: Path, tmp_path: Path, keep: int, reason: str) -> None:
    path = tmp_path / "cut.tfrecord"
    path.write_bytes((waymo_dir / FILE_637).read_bytes()[:keep])
    e = _error(path)
    assert (e.field, e.reason) == ("record 0", reason)


def test_flipped_bits_are_bad_crcs(waymo_dir: Path, tmp_path: Path) -> None:
    raw = bytearray((waymo_dir / FILE_637).read_bytes())
    data = raw.copy()
    data[500_000] ^= 0x10
    (tmp_path / "data.tfrecord").write_bytes(data)
    e = _error(tmp_path / "data.tfrecord")
    assert (e.field, e.reason) == ("record 0", "bad CRC of the 952947 data bytes at offset 12 (corrupt data)")
    length = raw.copy()
    length[2] ^= 0x01
    (tmp_path / "length.tfrecord").write_bytes(length)
    e = _error(tmp_path / "length.tfrecord")
    assert e.reason == "bad CRC of the length field at offset 0 (not a TFRecord file, or corrupt)"


def test_garbage_file(tmp_path: Path) -> None:
    path = tmp_path / "garbage.tfrecord"
    path.write_bytes(b"this is not a tfrecord file at all\n" * 10)
    assert _error(path).reason == "bad CRC of the length field at offset 0 (not a TFRecord file, or corrupt)"


def test_good_scenes_come_before_the_error(waymo_dir: Path, tmp_path: Path) -> None:
    path = tmp_path / "two.tfrecord"
    path.write_bytes((waymo_dir / FILE_W0).read_bytes() + b"\x00\x01\x02")
    reader = read_file(path)
    assert next(reader).scenario_id == "eb4b91b10ca94ff2_w0"
    with pytest.raises(InputError, match=r"two\.tfrecord: record 1: truncated: expected 12 header bytes at offset"):
        next(reader)


def test_record_that_is_not_a_scenario(tmp_path: Path) -> None:
    path = tmp_path / "bad.tfrecord"
    write_records(path, [b"\xff\xff\xff"])
    e = _error(path)
    assert e.field == "record 0" and e.reason.startswith("not a Waymo Scenario proto")


def test_missing_file_and_find_inputs(waymo_dir: Path, tmp_path: Path) -> None:
    assert _error(tmp_path / "absent.tfrecord").reason.startswith("cannot read file")
    assert find_inputs([waymo_dir]) == [waymo_dir / FILE_637, waymo_dir / FILE_W0, waymo_dir / FILE_W1]
    assert find_inputs([waymo_dir / FILE_W1]) == [waymo_dir / FILE_W1]
    with pytest.raises(InputError, match="no such file or directory"):
        find_inputs([tmp_path / "nope"])
    with pytest.raises(InputError, match="no file whose name contains '.tfrecord'"):
        find_inputs([tmp_path])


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
    scene, dropped = _one(waymo_dir / FILE_637)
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
    scene, dropped = _one(waymo_dir / name)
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
    scene, _ = _one(waymo_dir / name)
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


# --- hand-built scenarios -------------------------------------------------------------------------------


def _state(track, valid: bool, x: float = 0.0, length: float = 4.0, width: float = 2.0) -> None:
    track.states.add(
        center_x=x, center_y=-x, heading=0.5, velocity_x=1.5, velocity_y=-0.5, length=length, width=width, valid=valid
    )


def _points(msg, *xy: tuple[float, float]) -> None:
    for x, y in xy:
        msg.add(x=x, y=y, z=9.0)


def _scenario() -> Scenario:
    s = Scenario(scenario_id="hand", current_time_index=1, sdc_track_index=0, timestamps_seconds=[0, 0.1, 0.2, 0.3])
    a = s.tracks.add(id=7, object_type=1)
    for t, length in enumerate((4.0, 4.2, 5.0, 5.0)):
        _state(a, True, x=float(t), length=length)
    b = s.tracks.add(id=8, object_type=0)  # UNSET, never a positive size
    _state(b, False, x=5.0)
    _state(b, True, x=1.0, length=0.0)
    _state(b, False, x=5.0)
    _state(b, False, x=5.0)
    c = s.tracks.add(id=9, object_type=2)  # only a future state has a size
    for t in range(4):
        _state(c, t == 3, x=2.0, length=0.5, width=0.4)
    s.tracks_to_predict.add(track_index=0)
    s.tracks_to_predict.add(track_index=1)
    f = s.map_features.add(id=100)
    f.lane.type, f.lane.speed_limit_mph = 3, 10.0
    _points(f.lane.polyline, (0, 0), (1, 0), (2, 0))
    f.lane.entry_lanes.extend([101])
    f.lane.exit_lanes.extend([102, 999])
    f.lane.left_neighbors.add(feature_id=101)
    f.lane.right_neighbors.add(feature_id=102)
    _points(s.map_features.add(id=101).lane.polyline, (5, 5))
    f = s.map_features.add(id=102)
    f.lane.type = 1
    _points(f.lane.polyline, (2, 0), (3, 0))
    f = s.map_features.add(id=200)
    f.road_line.type = 7
    _points(f.road_line.polyline, (0, 1), (3, 1))
    _points(s.map_features.add(id=201).road_edge.polyline, (0, 2))
    _points(s.map_features.add(id=300).crosswalk.polygon, (0, 0), (1, 0), (1, 1), (0, 1), (0, 0))
    _points(s.map_features.add(id=301).driveway.polygon, (0, 0), (1, 0))
    f = s.map_features.add(id=400)
    f.stop_sign.lane.extend([100, 555])
    f.stop_sign.position.x, f.stop_sign.position.y = 1.0, 2.0
    s.map_features.add(id=401).stop_sign.lane.extend([100])
    _points(s.map_features.add(id=500).speed_bump.polygon, (0, 0), (1, 0), (1, 1))
    s.map_features.add(id=600)
    s.dynamic_map_states.add().lane_states.add(lane=100, state=6)
    signal = s.dynamic_map_states.add().lane_states.add(lane=100, state=8)
    signal.stop_point.x, signal.stop_point.y = 3.0, 4.0
    return s


def _convert(tmp_path: Path, scenario: Scenario) -> tuple:
    path = tmp_path / "hand.tfrecord"
    write_records(path, [scenario.SerializeToString()])
    return _one(path)


def test_hand_built_scenario(tmp_path: Path) -> None:
    scene, dropped = _convert(tmp_path, _scenario())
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
    s = _scenario()
    mutate(s)
    path = tmp_path / "bad.tfrecord"
    write_records(path, [s.SerializeToString()])
    e = _error(path)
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


# --- bulk decoding of serialized points and states ------------------------------------------------------

MapPoint, ObjectState = CLASSES["MapPoint"], CLASSES["ObjectState"]
STATE_NAMES = ("center_x", "center_y", "heading", "velocity_x", "velocity_y", "valid", "length", "width")


@pytest.mark.parametrize("name", [FILE_637, FILE_W0])
def test_decode_records_equals_protobuf_on_real_scenes(waymo_dir: Path, name: str) -> None:
    (data,) = list(iter_records(waymo_dir / name))
    raw, full = parse_scenario(data, name, 0), parse_scenario(data, name, 0, raw=False)
    states = decode_records([r for t in raw.tracks for r in t.states], ObjectState, STATE_NAMES)
    expected = [[float(getattr(s, n)) for n in STATE_NAMES] for t in full.tracks for s in t.states]
    np.testing.assert_array_equal(states, expected)
    records = [r for f in raw.map_features if f.HasField("lane") for r in f.lane.polyline]
    expected = [[p.x, p.y] for f in full.map_features if f.HasField("lane") for p in f.lane.polyline]
    np.testing.assert_array_equal(decode_records(records, MapPoint, ("x", "y")), expected)


def test_decode_records_odd_layouts() -> None:
    x, y = np.float64(1.25).tobytes(), np.float64(-7.5).tobytes()
    records = [
        MapPoint(x=1.0, y=2.0, z=3.0).SerializeToString(),
        MapPoint(x=4.0, y=5.0).SerializeToString(),  # no z: 18 bytes
        b"\x11" + y + b"\x09" + x,  # fields out of order, same length as the previous record
        b"",  # every field unset
        b"\x09" + x + b"\x09" + y,  # x twice: the last one wins
        MapPoint(x=6.0, y=7.0, z=8.0).SerializeToString() + b"\x20\x05",  # an unknown varint field 4
        MapPoint(x=9.0, y=10.0, z=11.0).SerializeToString(),
    ]
    expected = [[1, 2], [4, 5], [1.25, -7.5], [0, 0], [-7.5, 0], [6, 7], [9, 10]]
    np.testing.assert_array_equal(decode_records(records, MapPoint, ("x", "y")), expected)
    state = ObjectState(center_x=1.0, valid=True, length=2.5).SerializeToString()
    odd_bool = ObjectState(center_x=1.0).SerializeToString() + b"\x58\x02"  # a bool varint of 2 is true
    np.testing.assert_array_equal(
        decode_records([state, odd_bool], ObjectState, ("center_x", "valid", "length")),
        [[1.0, 1.0, 2.5], [1.0, 1.0, 0.0]],
    )
    with pytest.raises(BadRecord) as info:
        decode_records(records[:2] + [b"\x09\x00", b"\xff"], MapPoint, ("x",))
    assert info.value.index == 2


def test_corrupt_point_and_state_name_the_feature(tmp_path: Path) -> None:
    s = RAW_CLASSES["Scenario"].FromString(_scenario().SerializeToString())
    s.map_features[2].lane.polyline.append(b"\x09\x01")
    e = _convert_error(tmp_path, s)
    assert (e.field, e.reason) == ("record 0: map_features[2].lane", "corrupt point (not a valid MapPoint)")
    s = RAW_CLASSES["Scenario"].FromString(_scenario().SerializeToString())
    s.tracks[1].states[2] = b"\x11\x00"
    e = _convert_error(tmp_path, s)
    assert (e.field, e.reason) == ("record 0: tracks[1].states[2]", "corrupt state (not a valid ObjectState)")


def _convert_error(tmp_path: Path, scenario) -> InputError:
    path = tmp_path / "bad.tfrecord"
    write_records(path, [scenario.SerializeToString()])
    return _error(path)
