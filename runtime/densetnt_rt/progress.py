"""A small progress bar on stderr (click only) that every long command shares."""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from typing import TypeVar

T = TypeVar("T")


class Progress:
    """``for x in Progress(items, "converting"): ...``; ``.note`` sets a suffix (e.g. a loss)."""

    def __init__(self, items: Iterable[T], label: str, total: int | None = None, unit: str = "it") -> None:
        self.items = items
        self.label = label
        self.total = total if total is not None else (len(items) if hasattr(items, "__len__") else None)
        self.unit = unit
        self.note = ""
        self.count = 0
        self.start = time.perf_counter()
        self._last_draw = 0.0
        self.enabled = sys.stderr.isatty()

    def __iter__(self) -> Iterator[T]:
        for x in self.items:
            yield x
            self.advance()
        self.close()

    def advance(self, n: int = 1) -> None:
        self.count += n
        now = time.perf_counter()
        if now - self._last_draw > 0.2 or (self.total is not None and self.count >= self.total):
            self._last_draw = now
            self._draw(now)

    @property
    def rate(self) -> float:
        return self.count / max(time.perf_counter() - self.start, 1e-9)

    def _draw(self, now: float) -> None:
        if not self.enabled:
            return
        if self.total:
            frac = min(1.0, self.count / self.total)
            bar = "#" * int(frac * 24) + "-" * (24 - int(frac * 24))
            head = f"{self.label} [{bar}] {self.count}/{self.total}"
        else:
            head = f"{self.label} {self.count}"
        sys.stderr.write(f"\r{head} {self.rate:.1f} {self.unit}/s {self.note}\033[K")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            self._draw(time.perf_counter())
            sys.stderr.write("\n")
            sys.stderr.flush()
