"""Reading and writing TFRecord files without TensorFlow.

A record is ``uint64 length`` (little endian), ``uint32 masked_crc32c(length bytes)``, ``length`` data bytes,
``uint32 masked_crc32c(data)``. Both checksums are verified; every framing problem is an
:class:`~densetnt_rt.errors.InputError` naming the file and the record, e.g.
``a.tfrecord: record 0: truncated: expected 952947 data bytes and a 4-byte CRC at offset 12, got 100 bytes``
or ``a.tfrecord: record 2: bad CRC of the 952947 data bytes at offset 1905922 (corrupt data)``.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterable, Iterator
from typing import BinaryIO, Final

from densetnt_rt.atomic import atomic_open
from densetnt_rt.errors import InputError
from densetnt_rt.readers.waymo.crc32c import masked_crc32c

HEADER_BYTES: Final = 12  # uint64 length + uint32 CRC of the length
FOOTER_BYTES: Final = 4  # uint32 CRC of the data


def encode_record(data: bytes) -> bytes:
    """The framed bytes of one record holding ``data``."""
    length = struct.pack("<Q", len(data))
    return length + struct.pack("<I", masked_crc32c(length)) + data + struct.pack("<I", masked_crc32c(data))


def write_records(path: str | os.PathLike[str], records: Iterable[bytes]) -> None:
    """Write ``records`` as one TFRecord file, atomically."""
    with atomic_open(path, "wb") as f:
        for data in records:
            f.write(encode_record(data))


def iter_records(path: str | os.PathLike[str], start: int = 0, stop: int | None = None) -> Iterator[bytes]:
    """Yield the data of each record of the TFRecord file at ``path``, in order; with ``start`` / ``stop`` only
    records ``start <= index < stop`` (the ones before ``start`` are skipped by their length headers, unread).

    Raises :class:`InputError` at the first bad record, after yielding every good record before it.
    """
    name = str(path)
    with _open(name) as f:
        size = os.fstat(f.fileno()).st_size
        index = 0
        while f.tell() < size and (stop is None or index < stop):
            if index < start:
                _skip_record(f, name, index, size)
            else:
                yield _read_record(f, name, index, size)
            index += 1


def count_records(path: str | os.PathLike[str]) -> int:
    """Number of records of a TFRecord file, from the length headers alone (data and data CRCs are not read)."""
    name = str(path)
    with _open(name) as f:
        size = os.fstat(f.fileno()).st_size
        n = 0
        while f.tell() < size:
            _skip_record(f, name, n, size)
            n += 1
        return n


def _open(name: str) -> BinaryIO:
    try:
        return open(name, "rb")
    except OSError as e:
        raise InputError(name, "", f"cannot read file ({e.strerror or e})") from None


def _length(f: BinaryIO, name: str, index: int, size: int) -> int:
    """Read and check one record's header; the data length (the file has room for the data and its CRC)."""
    field = f"record {index}"
    start = f.tell()
    header = _read_exact(f, HEADER_BYTES, name, field, "header bytes")
    length_bytes, length_crc = header[:8], struct.unpack("<I", header[8:])[0]
    if masked_crc32c(length_bytes) != length_crc:
        reason = f"bad CRC of the length field at offset {start} (not a TFRecord file, or corrupt)"
        raise InputError(name, field, reason)
    (length,) = struct.unpack("<Q", length_bytes)
    left = size - f.tell()
    if length + FOOTER_BYTES > left:
        at = start + HEADER_BYTES
        reason = f"truncated: expected {length} data bytes and a 4-byte CRC at offset {at}, got {left} bytes"
        raise InputError(name, field, reason)
    return length


def _skip_record(f: BinaryIO, name: str, index: int, size: int) -> None:
    f.seek(_length(f, name, index, size) + FOOTER_BYTES, os.SEEK_CUR)


def _read_record(f: BinaryIO, name: str, index: int, size: int) -> bytes:
    field = f"record {index}"
    start = f.tell()
    length = _length(f, name, index, size)
    data = _read_exact(f, length, name, field, "data bytes")
    (data_crc,) = struct.unpack("<I", _read_exact(f, FOOTER_BYTES, name, field, "CRC bytes"))
    if masked_crc32c(data) != data_crc:
        reason = f"bad CRC of the {length} data bytes at offset {start + HEADER_BYTES} (corrupt data)"
        raise InputError(name, field, reason)
    return data


def _read_exact(f: BinaryIO, n: int, name: str, field: str, what: str) -> bytes:
    offset = f.tell()
    try:
        data = f.read(n)
    except OSError as e:
        raise InputError(name, field, f"cannot read {what} at offset {offset} ({e.strerror or e})") from None
    if len(data) != n:
        raise InputError(name, field, f"truncated: expected {n} {what} at offset {offset}, got {len(data)}")
    return data
