"""Typed access to a parsed JSON object that fails with the file and the dotted field path."""

from __future__ import annotations

import builtins
import math
from collections.abc import Iterator
from typing import Any, NoReturn

import numpy as np

from densetnt_rt.errors import InputError

_MISSING = object()
COORD_LIMIT_M = 1e8  # world coordinates beyond this (2.5x the Earth's circumference) are corrupt data
SPEED_LIMIT_MPS = 1e3
HEADING_LIMIT_RAD = 1e4
SIZE_LIMIT_M = 1e3  # agent boxes and lane widths


def _kind(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, (int, float)):
        return "a number"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, list):
        return "a list"
    if isinstance(v, dict):
        return "an object"
    return type(v).__name__


class Fields:
    """A JSON object at ``prefix`` inside file ``name``."""

    def __init__(self, name: str, obj: Any, prefix: str) -> None:
        self.name = name
        self.prefix = prefix
        if not isinstance(obj, dict):
            raise InputError(name, prefix or "(document)", f"expected an object, got {_kind(obj)}")
        self.obj = obj

    def path(self, key: str) -> str:
        return f"{self.prefix}.{key}" if self.prefix else key

    def fail(self, key: str, reason: str) -> NoReturn:
        raise InputError(self.name, self.path(key), reason)

    def has(self, key: str) -> bool:
        return key in self.obj

    def raw(self, key: str, default: Any = _MISSING) -> Any:
        if key not in self.obj:
            if default is _MISSING:
                self.fail(key, "missing required field")
            return default
        return self.obj[key]

    def child(self, key: str) -> Fields:
        return Fields(self.name, self.raw(key), self.path(key))

    def list(self, key: str, default: Any = _MISSING) -> Iterator[Fields]:
        v = self.raw(key, default)
        if not isinstance(v, list):
            self.fail(key, f"expected a list, got {_kind(v)}")
        return (Fields(self.name, item, f"{self.path(key)}[{i}]") for i, item in enumerate(v))

    def str(self, key: builtins.str, default: Any = _MISSING) -> builtins.str:
        v = self.raw(key, default)
        if not isinstance(v, str):
            self.fail(key, f"expected a string, got {_kind(v)}")
        return v

    def optional_str(self, key: builtins.str) -> builtins.str | None:
        v = self.raw(key, None)
        if v is not None and not isinstance(v, str):
            self.fail(key, f"expected a string or null, got {_kind(v)}")
        return v

    def str_list(self, key: builtins.str, default: Any = _MISSING) -> builtins.list[builtins.str]:
        v = self.raw(key, default)
        if not isinstance(v, list):
            self.fail(key, f"expected a list of strings, got {_kind(v)}")
        for i, item in enumerate(v):
            if not isinstance(item, str):
                raise InputError(self.name, f"{self.path(key)}[{i}]", f"expected a string, got {_kind(item)}")
        return v

    def bool(self, key: builtins.str, default: Any = _MISSING) -> builtins.bool:
        v = self.raw(key, default)
        if not isinstance(v, bool):
            self.fail(key, f"expected true or false, got {_kind(v)}")
        return v

    def number(
        self,
        key: builtins.str,
        default: Any = _MISSING,
        *,
        positive: builtins.bool = False,
        maximum: float | None = None,
    ) -> float:
        v = self.raw(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(key, f"expected a number, got {_kind(v)}")
        if not math.isfinite(v):
            self.fail(key, f"expected a finite number, got {v}")
        if positive and v <= 0:
            self.fail(key, f"expected a positive number, got {v}")
        if maximum is not None and v > maximum:
            self.fail(key, f"{v:g} is larger than the plausible maximum {maximum:g}")
        return float(v)

    def optional_number(
        self, key: builtins.str, *, positive: builtins.bool = False, maximum: float | None = None
    ) -> float | None:
        if self.raw(key, None) is None:
            return None
        return self.number(key, positive=positive, maximum=maximum)

    def integer(self, key: builtins.str, *, minimum: int | None = None) -> int:
        v = self.raw(key)
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(key, f"expected an integer, got {_kind(v)}")
        if minimum is not None and v < minimum:
            self.fail(key, f"expected an integer >= {minimum}, got {v}")
        return v

    def matrix(
        self,
        key: builtins.str,
        *,
        columns: int,
        min_rows: int = 0,
        vector: builtins.bool = False,
        limits: tuple[float, ...] | None = None,
    ) -> np.ndarray:
        """A list of rows of ``columns`` finite numbers as (R, columns) float64, or one row as (columns,).

        ``limits`` gives the largest magnitude allowed per column (default: ``COORD_LIMIT_M`` for every column)."""
        v = self.raw(key)
        rows = [v] if vector else v
        if not isinstance(rows, list):
            self.fail(key, f"expected a list, got {_kind(v)}")
        try:
            arr = np.asarray(rows, dtype=np.float64)
            ok = arr.ndim == 2 and arr.shape[1] == columns or (arr.size == 0 and not vector)
        except (ValueError, TypeError):
            ok = False
        if not ok:
            self._find_bad_row(key, rows, columns, vector)
        if arr.size == 0:
            arr = arr.reshape(0, columns)
        if arr.shape[0] < min_rows:
            self.fail(key, f"expected at least {min_rows} points, got {arr.shape[0]}")
        finite = np.isfinite(arr)
        if not finite.all():
            r, c = np.argwhere(~finite)[0]
            where = f"{key}[{c}]" if vector else f"{key}[{r}][{c}]"
            self.fail(where, f"expected a finite number, got {arr[r, c]}")
        lim = np.array(limits if limits is not None else (COORD_LIMIT_M,) * columns)
        over = np.abs(arr) > lim
        if over.any():
            r, c = np.argwhere(over)[0]
            where = f"{key}[{c}]" if vector else f"{key}[{r}][{c}]"
            self.fail(where, f"{arr[r, c]:g} is outside the plausible range +-{lim[c]:g}")
        return arr[0] if vector else arr

    def _find_bad_row(self, key: builtins.str, rows: Any, columns: int, vector: builtins.bool) -> NoReturn:
        for r, row in enumerate(rows):
            where = key if vector else f"{key}[{r}]"
            if not isinstance(row, list):
                self.fail(where, f"expected a list of {columns} numbers, got {_kind(row)}")
            if len(row) != columns:
                self.fail(where, f"expected {columns} numbers, got {len(row)}")
            for c, x in enumerate(row):
                if isinstance(x, bool) or not isinstance(x, (int, float)):
                    self.fail(f"{where}[{c}]", f"expected a number, got {_kind(x)}")
        self.fail(key, f"expected rows of {columns} numbers")
