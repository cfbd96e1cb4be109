"""Record ranges and counts of a TFRecord file: skipped records are stepped over by their length headers."""

from __future__ import annotations

import pytest

from densetnt_rt.errors import InputError
from densetnt_rt.readers.waymo.tfrecord import count_records, iter_records, write_records


def test_ranges_and_counts(tmp_path):
    path = tmp_path / "r.tfrecord"
    data = [bytes([k]) * (k + 1) for k in range(6)]
    write_records(path, data)
    assert count_records(path) == 6
    assert list(iter_records(path)) == data
    assert list(iter_records(path, start=2, stop=4)) == data[2:4]
    assert list(iter_records(path, start=5)) == data[5:]
    assert list(iter_records(path, start=9)) == []


def test_a_truncated_record_is_named_even_when_skipped(tmp_path):
    path = tmp_path / "r.tfrecord"
    write_records(path, [b"abc", b"defgh"])
    path.write_bytes(path.read_bytes()[:-3])
    with pytest.raises(InputError, match="record 1: truncated"):
        count_records(path)
    with pytest.raises(InputError, match="record 1: truncated"):
        list(iter_records(path, start=2))
