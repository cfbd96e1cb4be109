"""The protobuf wire format, as much as a submission needs: varints, length-delimited fields, packed floats.

https://protobuf.dev/programming-guides/encoding/: a field is a key (number << 3 | wire type) then its value;
wire type 0 varint, 2 length-delimited, 5 32-bit.
"""

from __future__ import annotations

import struct

import numpy as np

VARINT, LENGTH, FIXED32 = 0, 2, 5


def varint(value: int) -> bytes:
    """Base-128 varint of a non-negative int (negative int32 as its 64-bit two's complement, as protobuf does)."""
    if value < 0:
        value += 1 << 64
    out = bytearray()
    while True:
        byte, value = value & 0x7F, value >> 7
        out.append(byte | (0x80 if value else 0))
        if not value:
            return bytes(out)


def key(number: int, wire_type: int) -> bytes:
    return varint(number << 3 | wire_type)


def int_field(number: int, value: int) -> bytes:
    """int32 / int64 / enum / bool."""
    return key(number, VARINT) + varint(int(value))


def float_field(number: int, value: float) -> bytes:
    return key(number, FIXED32) + struct.pack("<f", float(value))


def bytes_field(number: int, payload: bytes) -> bytes:
    """A string, bytes or embedded message."""
    return key(number, LENGTH) + varint(len(payload)) + payload


def string_field(number: int, text: str) -> bytes:
    return bytes_field(number, text.encode("utf-8"))


def packed_floats(number: int, values: np.ndarray) -> bytes:
    """A ``repeated float [packed = true]`` field: (N,) values as little-endian float32."""
    return bytes_field(number, np.asarray(values, dtype="<f4").tobytes())
