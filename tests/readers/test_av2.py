"""The Argoverse 2 reader on the recorded scenes in ../shared/data, hand-made geometry, and broken inputs."""

from __future__ import annotations

import json
import logging
import shutil
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest

from densetnt_rt.errors import InputError
from densetnt_rt.readers.av2 import convert_scenario, find_inputs, read_file
from densetnt_rt.readers.av2.lane_geometry import boundary_centerlines_and_widths, resample_by_arc_length
from densetnt_rt.scene.io import load_scene, save_scene, scene_from_dict, scene_to_dict
from densetnt_rt.scene.model import Scene
from tests.conftest import SHARED_DATA

DATA = SHARED_DATA
AV2_ID = "0a1e6f0a-1817-4a98-b02e-db8c9327d151"
AV2_DIR = DATA / "av2" / AV2_ID
SENSOR_DIRS = sorted((DATA / "av2_sensor").glob("adcf7d18-*_w0_*"))

needs_av2 = pytest.mark.skipif(not AV2_DIR.is_dir(), reason=f"AV2 test scenario not found at {AV2_DIR}")
needs_sensor = pytest.mark.skipif(not SENSOR_DIRS, reason=f"AV2 sensor scenes not found under {DATA / 'av2_sensor'}")


@pytest.fixture(scope="module")
def av2_scene() -> Scene:
    if not AV2_DIR.is_dir():
        pytest.skip(f"AV2 test scenario not found at {AV2_DIR}")
    return convert_scenario(AV2_DIR).scene


def _copy(folder: Path, tmp_path: Path) -> tuple[Path, Path, Path]:
    dst = tmp_path / folder.name
    shutil.copytree(folder, dst)
    return dst, next(dst.glob("scenario_*.parquet")), next(dst.glob("log_map_archive_*.json"))


def _error(folder: Path) -> InputError:
    with pytest.raises(InputError) as info:
        list(read_file(folder))
    assert "\n" not in str(info.value)
    return info.value


TableEdit = Callable[[pa.Table], pa.Table]


def _set_column(table: pa.Table, name: str, values: np.ndarray) -> pa.Table:
    return table.set_column(table.schema.get_field_index(name), name, [values])


def _edit_row(name: str, row: int, value: object) -> TableEdit:
    def edit(table: pa.Table) -> pa.Table:
        values = table[name].to_numpy(zero_copy_only=False).copy()
        values[row] = value
        return _set_column(table, name, values)

    return edit


def _drop_row(track_id: str, step: int) -> TableEdit:
    def edit(t: pa.Table) -> pa.Table:
        return t.filter(pc.invert(pc.and_(pc.equal(t["track_id"], track_id), pc.equal(t["timestep"], step))))

    return edit


# ---- the Austin motion-forecasting scenario ----


@needs_av2
def test_av2_scenario_counts(av2_scene: Scene) -> None:
    s = av2_scene
    assert (s.scenario_id, s.source, s.dt_s, s.num_steps, s.current_index) == (AV2_ID, "av2", 0.1, 110, 49)
    assert len(s.tracks) == 58
    assert s.targets == ("138951", "139344")
    assert s.sdc == "AV"
    assert Counter(t.type for t in s.tracks) == {"vehicle": 32, "other": 14, "pedestrian": 12}
    m = s.map
    assert (len(m.lanes), len(m.crosswalks), len(m.drivable_areas), len(m.road_edges)) == (71, 6, 2, 2)
    assert len(m.road_lines) == 121  # 142 lane boundaries, 21 shared by two lanes
    assert (len(m.stop_signs), len(s.signals)) == (0, 0)


@needs_av2
def test_av2_dense_states_match_parquet_rows(av2_scene: Scene) -> None:
    table = pq.read_table(next(AV2_DIR.glob("*.parquet")))
    rows = table.filter(pc.equal(table["track_id"], "138951"))
    steps = rows["timestep"].to_numpy()
    cols = ["position_x", "position_y", "heading", "velocity_x", "velocity_y"]
    expected = np.stack([rows[c].to_numpy() for c in cols], axis=1)
    focal = av2_scene.track("138951")
    assert (focal.type, focal.length_m, focal.width_m) == ("vehicle", 4.5, 2.0)
    np.testing.assert_array_equal(focal.states[steps, :5], expected)
    assert focal.valid.all()
    partial = av2_scene.track("138902")  # seen at timesteps 0..48 only
    assert int(partial.valid.sum()) == 49 and partial.valid[:49].all()
    assert partial.states[0, 0] == -436.0898832937501
    assert not partial.states[49:].any()


@needs_av2
def test_av2_map_elements(av2_scene: Scene) -> None:
    m = av2_scene.map
    lanes = {lane.id: lane for lane in m.lanes}
    lane = lanes["205119120"]
    assert (lane.type, lane.is_intersection) == ("bike", False)
    assert (lane.predecessors, lane.successors) == (("205119219",), ("205119659",))
    assert (lane.left_neighbors, lane.right_neighbors) == (("205119290",), ())
    assert lane.centerline.shape == (18, 2) and tuple(lane.centerline[0]) == (-438.53, 1317.34)
    # the archive names 88 predecessors and 87 successors; 9 and 8 of them lie outside the cropped map
    assert sum(len(x.predecessors) for x in m.lanes) == 79
    assert sum(len(x.successors) for x in m.lanes) == 79
    refs = {r for x in m.lanes for r in (*x.predecessors, *x.successors, *x.left_neighbors, *x.right_neighbors)}
    assert refs <= set(lanes)
    crosswalk = next(p for p in m.crosswalks if p.id == "13294505")
    expected = [[-435.15, 1475.88], [-436.23, 1462.4], [-432.61, 1462.08], [-431.73, 1476.2]]
    np.testing.assert_array_equal(crosswalk.points, expected)
    area = next(p for p in m.drivable_areas if p.id == "11055391")
    edge = next(p for p in m.road_edges if p.id == "11055391")
    assert area.points.shape == (153, 2) and edge.points.shape == (154, 2) and edge.type == "boundary"
    np.testing.assert_array_equal(edge.points[-1], area.points[0])
    lines = {p.id: p for p in m.road_lines}
    # 205119120's left boundary is 205119290's left boundary reversed: emitted once
    assert "205119120_left" in lines and "205119290_left" not in lines
    assert lines["205119120_left"].type == "dashed_yellow" and lines["205119120_right"].type == "solid_white"


@needs_av2
def test_av2_round_trip(av2_scene: Scene, tmp_path: Path) -> None:
    doc = scene_to_dict(av2_scene)
    assert scene_to_dict(scene_from_dict(doc)) == doc
    path = tmp_path / "scene.json.gz"
    save_scene(av2_scene, path)
    loaded = load_scene(path)
    assert scene_to_dict(loaded) == doc
    assert loaded.targets == av2_scene.targets and loaded.map.lanes[5].id == av2_scene.map.lanes[5].id


@needs_av2
def test_scored_track_without_current_state_is_reported(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    folder, parquet, _ = _copy(AV2_DIR, tmp_path)
    pq.write_table(_drop_row("139344", 49)(pq.read_table(parquet)), parquet)
    conversion = convert_scenario(folder)
    assert conversion.excluded_scored == ("139344",)
    assert conversion.scene.targets == ("138951",)
    with caplog.at_level(logging.WARNING, logger="densetnt_rt.readers.av2"):
        (scene,) = read_file(folder)
    assert scene.targets == ("138951",)
    assert "1 scored track(s) not made targets" in caplog.text and "139344" in caplog.text


# ---- the 11 scenes made from one Pittsburgh sensor log ----


@needs_sensor
@pytest.mark.parametrize("folder", SENSOR_DIRS, ids=lambda p: p.name[-5:])
def test_sensor_scene_converts(folder: Path) -> None:
    table = pq.read_table(next(folder.glob("*.parquet")), columns=["focal_track_id"])
    focal = table["focal_track_id"][0].as_py()
    s = convert_scenario(folder).scene
    assert (s.num_steps, s.current_index, len(s.tracks), s.sdc) == (110, 49, 107, "AV")
    assert s.targets[0] == focal and len(s.targets) == 39  # the focal track and 38 scored tracks
    m = s.map
    assert (len(m.lanes), len(m.crosswalks), len(m.drivable_areas), len(m.road_lines)) == (199, 11, 8, 297)
    assert Counter(lane.type for lane in m.lanes) == {"vehicle": 166, "bike": 19, "bus": 14}
    scene_from_dict(scene_to_dict(s))


@needs_sensor
def test_missing_centerline_is_boundary_mean(tmp_path: Path) -> None:
    folder, _, map_path = _copy(SENSOR_DIRS[0], tmp_path)
    stored = {lane.id: lane.centerline for lane in convert_scenario(folder).scene.map.lanes}
    doc = json.loads(map_path.read_text())
    for lane in doc["lane_segments"].values():
        del lane["centerline"]
    map_path.write_text(json.dumps(doc))
    lanes = {lane.id: lane for lane in convert_scenario(folder).scene.map.lanes}
    # lane 42806291 has straight two-point boundaries: the mean is a straight line between the end midpoints
    left = np.array([[1397.99, 191.56], [1366.83, 180.53]])
    right = np.array([[1396.68, 194.8], [1365.69, 183.86]])
    t = np.linspace(0.0, 1.0, 10)[:, None]
    mid = (left + right) / 2
    np.testing.assert_allclose(lanes["42806291"].centerline, (1 - t) * mid[0] + t * mid[1], atol=1e-9)
    gaps = np.linalg.norm((1 - t) * (left[0] - right[0]) + t * (left[1] - right[1]), axis=1)
    assert lanes["42806291"].width_m == pytest.approx(np.median(gaps), abs=1e-12)
    # the map's stored centrelines were made the same way (10 points, av2-api's convention)
    for lane_id, centerline in stored.items():
        np.testing.assert_allclose(lanes[lane_id].centerline, centerline, atol=1e-9)


# ---- geometry by hand ----


def test_resample_by_arc_length_by_hand() -> None:
    bent = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 3.0]])  # 4 m long, one repeated point
    dot = np.array([[2.0, 2.0], [2.0, 2.0]])
    out = resample_by_arc_length([bent, dot], 5)
    np.testing.assert_allclose(out[0], [[0, 0], [1, 0], [1, 1], [1, 2], [1, 3]], atol=1e-12)
    np.testing.assert_array_equal(out[1], np.full((5, 2), 2.0))


def test_centerline_and_width_by_hand() -> None:
    left = np.array([[0.0, 1.0], [10.0, 1.0]])
    right = np.array([[0.0, -1.0], [4.0, -1.0], [10.0, -1.0]])
    centerlines, widths_m = boundary_centerlines_and_widths([left], [right], num_points=6)
    np.testing.assert_allclose(centerlines[0], [[0, 0], [2, 0], [4, 0], [6, 0], [8, 0], [10, 0]], atol=1e-12)
    assert widths_m.tolist() == [2.0]


# ---- finding inputs ----


@needs_sensor
def test_find_inputs() -> None:
    assert find_inputs([DATA]) == sorted([AV2_DIR, *SENSOR_DIRS])
    parquet = next(SENSOR_DIRS[3].glob("*.parquet"))
    assert find_inputs([parquet, SENSOR_DIRS[3], SENSOR_DIRS[1]]) == [SENSOR_DIRS[1], SENSOR_DIRS[3]]


def test_find_inputs_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such file or directory"):
        find_inputs([tmp_path / "nowhere"])
    with pytest.raises(InputError, match="no AV2 scenario folder"):
        find_inputs([tmp_path])


# ---- broken inputs ----


@needs_av2
def test_truncated_parquet(tmp_path: Path) -> None:
    folder, parquet, _ = _copy(AV2_DIR, tmp_path)
    parquet.write_bytes(parquet.read_bytes()[:5000])
    e = _error(folder)
    assert e.path == str(parquet) and "unreadable parquet file" in e.reason


@needs_av2
@pytest.mark.parametrize("offset", [4, 1000, -3000], ids=["page-header", "snappy-data", "footer"])
def test_flipped_parquet_bytes(tmp_path: Path, offset: int) -> None:
    folder, parquet, _ = _copy(AV2_DIR, tmp_path)
    raw = bytearray(parquet.read_bytes())
    start = offset % len(raw)
    raw[start : start + 16] = bytes(b ^ 0xFF for b in raw[start : start + 16])
    parquet.write_bytes(bytes(raw))
    e = _error(folder)
    assert e.path == str(parquet) and "unreadable parquet file" in e.reason


@needs_av2
def test_flipped_bytes_anywhere_give_input_error_or_valid_scene(tmp_path: Path) -> None:
    folder, parquet, _ = _copy(AV2_DIR, tmp_path)
    original = parquet.read_bytes()
    for start in range(200, len(original) - 16, len(original) // 12):
        raw = bytearray(original)
        raw[start : start + 16] = bytes(b ^ 0x5A for b in raw[start : start + 16])
        parquet.write_bytes(bytes(raw))
        try:
            (scene,) = read_file(folder)
        except InputError as e:
            assert e.path == str(parquet) and "\n" not in str(e)
        else:
            scene_from_dict(scene_to_dict(scene))


@needs_av2
@pytest.mark.parametrize("column", ["heading", "observed", "focal_track_id"])
def test_missing_column(tmp_path: Path, column: str) -> None:
    folder, parquet, _ = _copy(AV2_DIR, tmp_path)
    pq.write_table(pq.read_table(parquet).drop_columns([column]), parquet)
    e = _error(folder)
    assert (e.path, e.field, e.reason) == (str(parquet), column, "missing required column")


TRACK = "row {} (track '138902', timestep {})"
NOT_FINITE = "expected a finite number, got "
PARQUET_CASES = {  # id: (edit, field, reason); rows 0..48 are track 138902 at timesteps 0..48
    "nan": (_edit_row("position_x", 7, np.nan), "position_x", TRACK.format(7, 7) + ": " + NOT_FINITE + "nan"),
    "inf": (_edit_row("position_y", 12, np.inf), "position_y", TRACK.format(12, 12) + ": " + NOT_FINITE + "inf"),
    "duplicate-step": (
        lambda t: pa.concat_tables([t, t.slice(5, 1)]),
        "timestep",
        "row 2434 (track '138902', timestep 5): the track has two rows for this timestep",
    ),
    "step-range": (_edit_row("timestep", 3, 110), "timestep", TRACK.format(3, 110) + ": 110 is outside 0..109"),
    "observed-flag": (
        _edit_row("observed", 10, False),
        "observed",
        TRACK.format(10, 10) + ": is not observed but timestep 49 is",
    ),
    "type-changes": (
        _edit_row("object_type", 20, "bus"),
        "object_type",
        "row 20 (track '138902'): differs from the track's first row",
    ),
    "two-focal-ids": (
        _edit_row("focal_track_id", 0, "139344"),
        "focal_track_id",
        "expected one value for the whole scenario, got 2: ['139344', '138951']",
    ),
    "dt": (
        lambda t: _set_column(t, "end_timestamp", t["start_timestamp"].to_numpy() + 5.45e9),
        "end_timestamp",
        "start/end timestamps over 110 steps give a 0.05 s step, expected 0.1 s",
    ),
    "float-steps": (
        lambda t: _set_column(t, "timestep", t["timestep"].to_numpy().astype(np.float64)),
        "timestep",
        "expected an integer column, got double",
    ),
    "focal-not-current": (
        _drop_row("138951", 49),
        "focal_track_id",
        "track '138951' has no row at the current timestep 49",
    ),
}


@needs_av2
@pytest.mark.parametrize("case", PARQUET_CASES)
def test_invalid_parquet_rows(tmp_path: Path, case: str) -> None:
    edit, field, reason = PARQUET_CASES[case]
    folder, parquet, _ = _copy(AV2_DIR, tmp_path)
    pq.write_table(edit(pq.read_table(parquet)), parquet)
    e = _error(folder)
    assert (e.path, e.field, e.reason) == (str(parquet), field, reason)


@needs_av2
def test_missing_parquet_and_missing_map(tmp_path: Path) -> None:
    folder, parquet, map_path = _copy(AV2_DIR, tmp_path)
    map_path.unlink()
    e = _error(folder)
    assert (e.path, e.reason) == (str(map_path), "map file not found")
    parquet.unlink()
    e = _error(folder)
    assert e.path == str(folder) and "expected one scenario_<id>.parquet, found none" in e.reason


@needs_av2
def test_broken_map_json(tmp_path: Path) -> None:
    folder, _, map_path = _copy(AV2_DIR, tmp_path)
    text = map_path.read_text()
    map_path.write_text(text[: len(text) // 2])
    e = _error(folder)
    assert e.path == str(map_path) and e.reason.startswith("invalid JSON at line 1 column")


LANE = "lane_segments.205119120"
MAP_CASES: dict[str, tuple[Callable[[dict], object], str, str]] = {  # id: (edit, field, reason)
    "no-drivable-areas": (lambda d: d.pop("drivable_areas"), "drivable_areas", "missing required field"),
    "no-boundary": (
        lambda d: d["lane_segments"]["205119120"].pop("left_lane_boundary"),
        f"{LANE}.left_lane_boundary",
        "missing required field",
    ),
    "lane-type": (
        lambda d: d["lane_segments"]["205119120"].update(lane_type="TRAM"),
        f"{LANE}.lane_type",
        "unknown lane type 'TRAM' (expected one of VEHICLE, BIKE, BUS)",
    ),
    "string-coordinate": (
        lambda d: d["pedestrian_crossings"]["13294505"]["edge1"][1].update(x="1.5"),
        "pedestrian_crossings.13294505.edge1[1].x",
        "expected a number, got a string",
    ),
    "null-boundary": (
        lambda d: d["drivable_areas"]["11055391"].update(area_boundary=None),
        "drivable_areas.11055391.area_boundary",
        "expected a list of points, got null",
    ),
    "id-mismatch": (
        lambda d: d["lane_segments"]["205119120"].update(id=7),
        f"{LANE}.id",
        "7 does not match its key '205119120'",
    ),
}


@needs_av2
@pytest.mark.parametrize("case", MAP_CASES)
def test_invalid_map_fields(tmp_path: Path, case: str) -> None:
    edit, field, reason = MAP_CASES[case]
    folder, _, map_path = _copy(AV2_DIR, tmp_path)
    doc = json.loads(map_path.read_text())
    edit(doc)
    map_path.write_text(json.dumps(doc))
    e = _error(folder)
    assert (e.path, e.field, e.reason) == (str(map_path), field, reason)
