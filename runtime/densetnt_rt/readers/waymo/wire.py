"""Bulk decoding of many small serialized messages (map points, object states) with numpy.

A serializer writes a message's fields in field-number order, so every ``ObjectState`` with the same fields
set has the same byte layout (59 bytes when all ten are set; 11 bytes for the usual invalid state holding
only ``center_z`` and ``valid``). Records are grouped by length; the layout of a group is read off its first
record, the whole group is viewed as a numpy structured array, and every record whose tag bytes (and
one-byte ``bool`` varints) do not match that layout is parsed by protobuf instead. The result equals
protobuf's parse field for field: unset fields read as 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Final

import numpy as np
from google.protobuf import descriptor, message

_FD = descriptor.FieldDescriptor


class BadRecord(ValueError):
    """Record ``index`` of a :func:`decode_records` call is not a valid serialized message."""

    def __init__(self, index: int, reason: str) -> None:
        self.index = index
        super().__init__(f"record {index}: {reason}")


# Field type -> (wire type, payload bytes, numpy dtype). bool is a varint, one byte for 0 and 1.
_FIXED: Final = {
    _FD.TYPE_DOUBLE: (1, 8, "<f8"),
    _FD.TYPE_FLOAT: (5, 4, "<f4"),
    _FD.TYPE_BOOL: (0, 1, "u1"),
}


def _layout(record: bytes, desc: descriptor.Descriptor) -> list[tuple[str, int, str]] | None:
    """[(field name, tag byte, numpy dtype)] of ``record`` in order, or None when it is not a simple layout
    (a field this module cannot view, an unknown or repeated field, a tag of more than one byte)."""
    layout: list[tuple[str, int, str]] = []
    pos = 0
    while pos < len(record):
        tag = record[pos]
        fd = desc.fields_by_number.get(tag >> 3)
        if tag >= 0x80 or fd is None or fd.type not in _FIXED or fd.is_repeated:
            return None
        wire_type, width, dtype = _FIXED[fd.type]
        if tag & 7 != wire_type or any(name == fd.name for name, _, _ in layout) or pos + 1 + width > len(record):
            return None
        if wire_type == 0 and record[pos + 1] >= 0x80:
            return None
        layout.append((fd.name, tag, dtype))
        pos += 1 + width
    return layout


def _view(group: list[bytes], layout: list[tuple[str, int, str]]) -> tuple[np.ndarray, np.ndarray]:
    """(structured array (G,), ok (G,) bool): the group seen through ``layout`` and which records match it."""
    dtype = np.dtype([item for name, _, dt in layout for item in ((f"tag_{name}", "u1"), (name, dt))])
    arr = np.frombuffer(b"".join(group), dtype=dtype)
    ok = np.ones(len(group), dtype=bool)
    for name, tag, dt in layout:
        ok &= arr[f"tag_{name}"] == tag
        if dt == "u1":
            ok &= arr[name] < 0x80
    return arr, ok


def decode_records(records: Sequence[bytes], cls: type[message.Message], names: Sequence[str]) -> np.ndarray:
    """(R, len(names)) float64: fields ``names`` of each record, a serialized ``cls`` message.

    Raises :class:`BadRecord` (with the index of the first bad record) for bytes that are not a ``cls``.
    """
    out = np.zeros((len(records), len(names)), dtype=np.float64)
    if not records:
        return out
    desc: Any = cls.DESCRIPTOR
    lengths = np.fromiter(map(len, records), dtype=np.int64, count=len(records))
    order = np.argsort(lengths, kind="stable")
    bad: list[int] = []
    starts = np.flatnonzero(np.r_[True, np.diff(lengths[order]) != 0])
    for idx in np.split(order, starts[1:]):
        group = list(records) if len(idx) == len(records) else [records[i] for i in idx]
        layout = _layout(group[0], desc)
        ok = np.zeros(len(idx), dtype=bool)
        if layout == []:  # empty records: every field unset, all zeros
            continue
        if layout is not None:
            arr, ok = _view(group, layout)
            present = {name: dt for name, _, dt in layout}
            for j, name in enumerate(names):
                if name in present:
                    values = arr[name][ok]
                    out[idx[ok], j] = values != 0 if present[name] == "u1" else values  # a bool is 0 or 1
        for k in np.flatnonzero(~ok):
            try:
                msg = cls.FromString(group[k])
            except message.DecodeError:
                bad.append(int(idx[k]))
                continue
            out[idx[k]] = [float(getattr(msg, name)) for name in names]
    if bad:
        raise BadRecord(min(bad), f"not a valid {desc.name}")
    return out
