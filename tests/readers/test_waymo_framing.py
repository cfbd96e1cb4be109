"""Waymo reader, below the Scenario: TFRecord framing and CRC32C, the bulk decoding of serialized points
and states, and clear one-line errors for truncated, corrupt or foreign files."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from densetnt_rt.errors import InputError
from densetnt_rt.readers.waymo import find_inputs, read_file
from densetnt_rt.readers.waymo.crc32c import crc32c, crc32c_numpy, crc32c_table, masked_crc32c
from densetnt_rt.readers.waymo.proto import CLASSES, parse_scenario
from densetnt_rt.readers.waymo.tfrecord import encode_record, iter_records, write_records
from densetnt_rt.readers.waymo.wire import BadRecord, decode_records
from tests.readers.waymo_helpers import (
    FILE_637,
    FILE_W0,
    FILE_W1,
    read_error,
)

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
    e = read_error(path)
    assert (e.field, e.reason) == ("record 0", reason)


def test_flipped_bits_are_bad_crcs(waymo_dir: Path, tmp_path: Path) -> None:
    raw = bytearray((waymo_dir / FILE_637).read_bytes())
    data = raw.copy()
    data[500_000] ^= 0x10
    (tmp_path / "data.tfrecord").write_bytes(data)
    e = read_error(tmp_path / "data.tfrecord")
    assert (e.field, e.reason) == ("record 0", "bad CRC of the 952947 data bytes at offset 12 (corrupt data)")
    length = raw.copy()
    length[2] ^= 0x01
    (tmp_path / "length.tfrecord").write_bytes(length)
    e = read_error(tmp_path / "length.tfrecord")
    assert e.reason == "bad CRC of the length field at offset 0 (not a TFRecord file, or corrupt)"


def test_garbage_file(tmp_path: Path) -> None:
    path = tmp_path / "garbage.tfrecord"
    path.write_bytes(b"this is not a tfrecord file at all\n" * 10)
    assert read_error(path).reason == "bad CRC of the length field at offset 0 (not a TFRecord file, or corrupt)"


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
    e = read_error(path)
    assert e.field == "record 0" and e.reason.startswith("not a Waymo Scenario proto")


def test_missing_file_and_find_inputs(waymo_dir: Path, tmp_path: Path) -> None:
    assert read_error(tmp_path / "absent.tfrecord").reason.startswith("cannot read file")
    assert find_inputs([waymo_dir]) == [waymo_dir / FILE_637, waymo_dir / FILE_W0, waymo_dir / FILE_W1]
    assert find_inputs([waymo_dir / FILE_W1]) == [waymo_dir / FILE_W1]
    with pytest.raises(InputError, match="no such file or directory"):
        find_inputs([tmp_path / "nope"])
    with pytest.raises(InputError, match="no file whose name contains '.tfrecord'"):
        find_inputs([tmp_path])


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
