"""Property-based byte fuzzing of the dataset readers: a Waymo TFRecord (bit flips, truncation, and payload
corruption re-framed with valid CRCs so the protobuf decoder and the converter see it) and an Argoverse 2
scenario (parquet bytes, map JSON bytes). Every mutant either converts to scenes that pass the scene
validator or raises one InputError line naming the file; never another exception."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from densetnt_rt.errors import InputError
from densetnt_rt.scene import scene_from_dict, scene_to_dict
from tests.conftest import SHARED_DATA

WAYMO_FILE = SHARED_DATA / "waymo" / "637f20cafde22ff8.tfrecord"
AV2_DIR = SHARED_DATA / "av2" / "0a1e6f0a-1817-4a98-b02e-db8c9327d151"
FUZZ = settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def _small_waymo_record() -> bytes:
    """The fixture's first scenario cut to 16 tracks, 50 lanes and 30 other map features (fast to fuzz)."""
    from densetnt_rt.readers.waymo.proto import parse_scenario
    from densetnt_rt.readers.waymo.tfrecord import iter_records

    msg = parse_scenario(next(iter(iter_records(WAYMO_FILE))), str(WAYMO_FILE), 0)
    keep = 16
    sdc = msg.sdc_track_index
    order = [sdc] + [i for i in range(len(msg.tracks)) if i != sdc][: keep - 1]
    tracks = [msg.tracks[i] for i in order]
    predict = [order.index(t.track_index) for t in msg.tracks_to_predict if t.track_index in order]
    del msg.tracks[:]
    msg.tracks.extend(tracks)
    msg.sdc_track_index = 0
    del msg.tracks_to_predict[:]
    for i in predict or [0]:
        msg.tracks_to_predict.add(track_index=i)
    lanes = [f for f in msg.map_features if f.HasField("lane")][:50]
    others = [f for f in msg.map_features if not f.HasField("lane")][:30]
    del msg.map_features[:]
    msg.map_features.extend(lanes + others)
    return msg.SerializeToString()


@pytest.fixture(scope="module")
def waymo_record() -> bytes:
    if not WAYMO_FILE.is_file():
        pytest.skip(f"{WAYMO_FILE} not found")
    return _small_waymo_record()


def _read_waymo(path: Path) -> None:
    from densetnt_rt.readers.waymo import read_file

    try:
        scenes = list(read_file(path))
    except InputError as e:
        assert e.path == str(path) and "\n" not in str(e), str(e)
        return
    for s in scenes:
        _check_scene(s)


def _check_scene(scene) -> None:
    again = scene_from_dict(scene_to_dict(scene))  # the deployment validator accepts it
    assert all(np.isfinite(t.states).all() for t in again.tracks)


def _mutate(data: bytes, edits: list[tuple[int, int]]) -> bytes:
    raw = bytearray(data)
    for pos, value in edits:
        raw[pos % len(raw)] ^= value
    return bytes(raw)


def _cut(data: bytes, keep: float | None) -> bytes:
    """The first ``keep`` fraction of ``data`` (all of it for None)."""
    return data if keep is None else data[: int(keep * len(data))]


EDITS = st.lists(st.tuples(st.integers(0, 2**31), st.integers(1, 255)), min_size=1, max_size=8)


def test_the_unmutated_small_record_converts(waymo_record, tmp_path):
    from densetnt_rt.readers.waymo import read_file
    from densetnt_rt.readers.waymo.tfrecord import write_records

    path = tmp_path / "x.tfrecord"
    write_records(path, [waymo_record])
    (scene,) = read_file(path)
    assert len(scene.tracks) >= 8 and scene.targets and len(scene.map.lanes) > 0


@FUZZ
@given(edits=EDITS)
def test_flipped_file_bytes(waymo_record, tmp_path, edits):
    from densetnt_rt.readers.waymo.tfrecord import encode_record

    path = tmp_path / "flip.tfrecord"
    path.write_bytes(_mutate(encode_record(waymo_record) * 2, edits))
    _read_waymo(path)


@FUZZ
@given(keep=st.floats(0.0, 0.999))
def test_truncated_file(waymo_record, tmp_path, keep):
    from densetnt_rt.readers.waymo.tfrecord import encode_record

    data = encode_record(waymo_record)
    path = tmp_path / "cut.tfrecord"
    path.write_bytes(data[: int(keep * len(data))])
    _read_waymo(path)


@FUZZ
@given(
    edits=EDITS, cut=st.one_of(st.none(), st.floats(0.0, 1.0)), insert=st.binary(max_size=12), where=st.floats(0.0, 1.0)
)
def test_corrupt_payload_with_valid_crcs(waymo_record, tmp_path, edits, cut, insert, where):
    """The framing is intact, so the bytes reach the protobuf decoder and the scene converter."""
    from densetnt_rt.readers.waymo.tfrecord import write_records

    data = _mutate(waymo_record, edits)
    at = int(where * len(data))
    data = data[:at] + insert + data[at:]
    if cut is not None:
        data = data[: int(cut * len(data))]
    path = tmp_path / "payload.tfrecord"
    write_records(path, [data])
    _read_waymo(path)


def test_a_share_of_payload_mutants_gets_past_the_framing_into_the_converter(waymo_record, tmp_path):
    """Re-framed payload mutants (valid CRCs) are not all stopped at the record layer: none fails on framing, some
    convert to scenes, some are refused by the protobuf decoder or the converter (field names past the record)."""
    from densetnt_rt.readers.waymo import read_file
    from densetnt_rt.readers.waymo.tfrecord import write_records

    rng = np.random.default_rng(7)
    outcomes = {"converted": 0, "refused past framing": 0, "framing": 0}
    for k in range(60):
        edits = [(int(rng.integers(0, 2**31)), int(rng.integers(1, 256))) for _ in range(int(rng.integers(1, 4)))]
        path = tmp_path / f"m{k}.tfrecord"
        write_records(path, [_mutate(waymo_record, edits)])
        try:
            scenes = list(read_file(path))
        except InputError as e:
            framing = "CRC" in e.reason or e.reason.startswith("truncated: expected")
            outcomes["framing" if framing else "refused past framing"] += 1
            continue
        for s in scenes:
            _check_scene(s)
        outcomes["converted"] += 1
    assert outcomes["framing"] == 0, outcomes
    assert outcomes["converted"] >= 20 and outcomes["refused past framing"] >= 5, outcomes  # seeded: 43 and 17


@pytest.fixture(scope="module")
def av2_bytes() -> tuple[bytes, bytes]:
    if not AV2_DIR.is_dir():
        pytest.skip(f"{AV2_DIR} not found")
    parquet = next(AV2_DIR.glob("scenario_*.parquet"))
    archive = next(AV2_DIR.glob("log_map_archive_*.json"))
    return parquet.read_bytes(), archive.read_bytes()


def _read_av2(folder: Path) -> None:
    from densetnt_rt.readers.av2 import read_file

    try:
        scenes = list(read_file(folder))
    except InputError as e:
        assert Path(e.path).parent == folder and "\n" not in str(e), str(e)
        return
    for s in scenes:
        _check_scene(s)


def _av2_folder(tmp_path: Path, parquet: bytes, archive: bytes) -> Path:
    folder = tmp_path / AV2_DIR.name
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir()
    (folder / f"scenario_{AV2_DIR.name}.parquet").write_bytes(parquet)
    (folder / f"log_map_archive_{AV2_DIR.name}.json").write_bytes(archive)
    return folder


@FUZZ
@given(edits=EDITS, keep=st.one_of(st.none(), st.floats(0.0, 1.0)))
def test_corrupt_parquet_bytes(av2_bytes, tmp_path, edits, keep):
    parquet, archive = av2_bytes
    _read_av2(_av2_folder(tmp_path, _cut(_mutate(parquet, edits), keep), archive))


@FUZZ
@given(
    edits=st.lists(
        st.tuples(st.integers(0, 2**31), st.sampled_from([1, 2, 4, 8, 16, 32, 64, 128])), min_size=1, max_size=6
    ),
    keep=st.one_of(st.none(), st.floats(0.0, 1.0)),
)
def test_corrupt_map_json_bytes(av2_bytes, tmp_path, edits, keep):
    parquet, archive = av2_bytes
    _read_av2(_av2_folder(tmp_path, parquet, _cut(_mutate(archive, edits), keep)))
