"""Reading an Argoverse 2 ``scenario_<id>.parquet`` into dense per-track state arrays.

AV2 stores one row per (track, timestep) at which the track was seen. This module checks the columns it
needs (name, type, no nulls), the per-scenario constants, the timestep grid and the ``observed`` flags,
then scatters the rows into ``(N, T, 6)`` states; steps without a row stay all zero (valid 0).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from densetnt_rt.errors import InputError

AV2_DT_S: Final = 0.1
DT_TOLERANCE: Final = 0.01  # relative: the step implied by the timestamps must be 0.1 s within 1 %
STATE_COLUMNS: Final = ("position_x", "position_y", "heading", "velocity_x", "velocity_y")


def _is_string(t: pa.DataType) -> bool:
    return pa.types.is_string(t) or pa.types.is_large_string(t)


def _is_number(t: pa.DataType) -> bool:
    return pa.types.is_integer(t) or pa.types.is_floating(t)


_KINDS: Final[dict[str, tuple[str, Callable[[pa.DataType], bool]]]] = {
    "bool": ("a boolean", pa.types.is_boolean),
    "string": ("a string", _is_string),
    "integer": ("an integer", pa.types.is_integer),
    "number": ("a number", _is_number),
}

REQUIRED_COLUMNS: Final = {
    "observed": "bool",
    "track_id": "string",
    "object_type": "string",
    "object_category": "integer",
    "timestep": "integer",
    "position_x": "number",
    "position_y": "number",
    "heading": "number",
    "velocity_x": "number",
    "velocity_y": "number",
    "scenario_id": "string",
    "start_timestamp": "number",
    "end_timestamp": "number",
    "num_timestamps": "integer",
    "focal_track_id": "string",
}


@dataclass(frozen=True)
class TrackTable:
    """The tracks of one scenario, densified.

    states: (N, T, 6) float64, columns ``x, y, heading, vx, vy, valid``.
    categories: (N,) int64, AV2 object_category (0 fragment, 1 unscored, 2 scored, 3 focal).
    """

    scenario_id: str
    focal_track_id: str
    current_index: int
    dt_s: float
    track_ids: tuple[str, ...]
    object_types: tuple[str, ...]
    categories: np.ndarray
    states: np.ndarray


def read_tracks(path: Path) -> TrackTable:
    """Read and check one scenario parquet file; every problem is an InputError naming ``path``."""
    name = str(path)
    table = _read_table(path)
    if table.num_rows == 0:
        raise InputError(name, "", "the scenario has no rows")
    enc = table.column("track_id").combine_chunks().dictionary_encode()
    track_ids = tuple(str(x) for x in enc.dictionary.to_pylist())
    rows = _Rows(name, np.asarray(enc.indices.to_numpy(), dtype=np.int64), track_ids)
    num_steps = int(_single(name, table, "num_timestamps"))  # type: ignore[call-overload]
    if num_steps < 2:
        raise InputError(name, "num_timestamps", f"expected at least 2 steps, got {num_steps}")
    dt_s = _check_dt(name, table, num_steps)
    steps = np.asarray(table.column("timestep").to_numpy(), dtype=np.int64)
    rows.check_steps(steps, num_steps)
    current = rows.check_observed(steps, table.column("observed").to_numpy())
    values = np.stack([np.asarray(table.column(c).to_numpy(), dtype=np.float64) for c in STATE_COLUMNS], axis=1)
    rows.check_finite(steps, values)
    type_codes = table.column("object_type").combine_chunks().dictionary_encode()
    type_of_track = rows.per_track("object_type", np.asarray(type_codes.indices.to_numpy(), dtype=np.int64))
    type_names = type_codes.dictionary.to_pylist()
    categories = rows.per_track("object_category", table.column("object_category").to_numpy().astype(np.int64))
    bad = (categories < 0) | (categories > 3)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(name, "object_category", f"track {track_ids[i]!r}: expected 0..3, got {categories[i]}")
    states = np.zeros((len(track_ids), num_steps, 6), dtype=np.float64)
    states[rows.track, steps, :5] = values
    states[rows.track, steps, 5] = 1.0
    return TrackTable(
        scenario_id=str(_single(name, table, "scenario_id")),
        focal_track_id=str(_single(name, table, "focal_track_id")),
        current_index=current,
        dt_s=dt_s,
        track_ids=track_ids,
        object_types=tuple(str(type_names[c]) for c in type_of_track),
        categories=categories,
        states=states,
    )


def _read_table(path: Path) -> pa.Table:
    name = str(path)
    try:
        parquet = pq.ParquetFile(path)
        schema = parquet.schema_arrow
    except (pa.ArrowException, OSError) as e:
        raise InputError(name, "", f"unreadable parquet file ({_first_line(e)})") from None
    for column, kind in REQUIRED_COLUMNS.items():
        if column not in schema.names:
            raise InputError(name, column, "missing required column")
        t = schema.field(column).type
        if pa.types.is_dictionary(t):
            t = t.value_type
        what, ok = _KINDS[kind]
        if not ok(t):
            raise InputError(name, column, f"expected {what} column, got {t}")
    try:
        table = parquet.read(columns=list(REQUIRED_COLUMNS))
    except (pa.ArrowException, OSError) as e:
        raise InputError(name, "", f"unreadable parquet file ({_first_line(e)})") from None
    for i, column in enumerate(table.column_names):
        col = table.column(i)
        if col.null_count:
            raise InputError(name, column, f"{col.null_count} null values")
        if pa.types.is_dictionary(col.type):
            table = table.set_column(i, column, col.cast(col.type.value_type))
    return table


def _first_line(e: BaseException) -> str:
    text = str(e).strip()
    return text.splitlines()[0] if text else type(e).__name__


def _single(name: str, table: pa.Table, column: str) -> object:
    """The one value a per-scenario column must hold in every row."""
    values = pc.unique(table.column(column)).to_pylist()
    if len(values) != 1:
        raise InputError(name, column, f"expected one value for the whole scenario, got {len(values)}: {values[:3]}")
    return values[0]


def _check_dt(name: str, table: pa.Table, num_steps: int) -> float:
    start_ns = float(_single(name, table, "start_timestamp"))  # type: ignore[arg-type]
    end_ns = float(_single(name, table, "end_timestamp"))  # type: ignore[arg-type]
    dt_s = (end_ns - start_ns) / (num_steps - 1) * 1e-9
    if not abs(dt_s - AV2_DT_S) <= DT_TOLERANCE * AV2_DT_S:
        reason = f"start/end timestamps over {num_steps} steps give a {dt_s:.6g} s step, expected {AV2_DT_S} s"
        raise InputError(name, "end_timestamp", reason)
    return AV2_DT_S


class _Rows:
    """Row-wise checks that name the offending row, its track and its timestep."""

    def __init__(self, name: str, track: np.ndarray, track_ids: tuple[str, ...]) -> None:
        self.name = name
        self.track = track  # (R,) int64 index into track_ids
        self.track_ids = track_ids

    def where(self, row: int, steps: np.ndarray | None = None) -> str:
        at = f"row {row} (track {self.track_ids[self.track[row]]!r}"
        return at + ("" if steps is None else f", timestep {steps[row]}") + ")"

    def check_steps(self, steps: np.ndarray, num_steps: int) -> None:
        bad = (steps < 0) | (steps >= num_steps)
        if bad.any():
            r = int(np.argmax(bad))
            raise InputError(self.name, "timestep", f"{self.where(r, steps)}: {steps[r]} is outside 0..{num_steps - 1}")
        key = self.track * num_steps + steps
        order = np.argsort(key, kind="stable")
        dup = np.flatnonzero(key[order][1:] == key[order][:-1])
        if dup.size:
            r = int(order[dup[0] + 1])
            raise InputError(self.name, "timestep", f"{self.where(r, steps)}: the track has two rows for this timestep")

    def check_observed(self, steps: np.ndarray, observed: np.ndarray) -> int:
        """The last observed timestep; every row at or before it must be observed, every later row not."""
        observed = np.asarray(observed, dtype=bool)
        if not observed.any():
            raise InputError(self.name, "observed", "no row is observed")
        current = int(steps[observed].max())
        bad = observed != (steps <= current)
        if bad.any():
            r = int(np.argmax(bad))
            raise InputError(
                self.name, "observed", f"{self.where(r, steps)}: is not observed but timestep {current} is"
            )
        return current

    def check_finite(self, steps: np.ndarray, values: np.ndarray) -> None:
        bad = ~np.isfinite(values)
        if bad.any():
            r, c = (int(v) for v in np.argwhere(bad)[0])
            raise InputError(
                self.name, STATE_COLUMNS[c], f"{self.where(r, steps)}: expected a finite number, got {values[r, c]}"
            )

    def per_track(self, column: str, values: np.ndarray) -> np.ndarray:
        """(N,) the value of a per-track column, checked to be the same on every row of the track."""
        _, first = np.unique(self.track, return_index=True)
        per_track = values[first]
        bad = values != per_track[self.track]
        if bad.any():
            r = int(np.argmax(bad))
            raise InputError(self.name, column, f"{self.where(r)}: differs from the track's first row")
        return per_track
