"""A small progress bar on stderr that every long command shares: redrawn in place on a terminal, one plain
line every LOG_EVERY_S seconds and one at the end when stderr is a file or a pipe (nohup, CI logs)."""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator, Sized
from typing import Generic, TypeVar

T = TypeVar("T")
LOG_EVERY_S = 30.0


class Progress(Generic[T]):
    """``for x in Progress(items, "converting"): ...``; ``.note`` sets a suffix (e.g. a loss); ``silent``
    shows nothing (the other ranks of a distributed run); ``done``: how many of ``total`` were done before (a
    resumed run), counted in the position but not in the rate."""

    def __init__(
        self,
        items: Iterable[T],
        label: str,
        total: int | None = None,
        unit: str = "it",
        silent: bool = False,
        done: int = 0,
    ) -> None:
        self.items = items
        self.label = label
        self.total = total if total is not None else (len(items) if isinstance(items, Sized) else None)
        self.unit = unit
        self.note = ""
        self.count = self.done = done
        self.start = time.perf_counter()
        self._last_draw = 0.0
        self._last_log = self.start
        self.enabled = sys.stderr.isatty()
        self.silent = silent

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
        return (self.count - self.done) / max(time.perf_counter() - self.start, 1e-9)

    def _line(self, bar: bool) -> str:
        if self.total:
            frac = min(1.0, self.count / self.total)
            fill = f" [{'#' * int(frac * 24)}{'-' * (24 - int(frac * 24))}]" if bar else ""
            head = f"{self.label}{fill} {self.count}/{self.total}"
        else:
            head = f"{self.label} {self.count}"
        return f"{head} {self.rate:.1f} {self.unit}/s {self.note}".rstrip()

    def _draw(self, now: float) -> None:
        if self.silent:
            return
        if self.enabled:
            sys.stderr.write(f"\r{self._line(True)}\033[K")
        elif now - self._last_log >= LOG_EVERY_S:
            self._last_log = now
            sys.stderr.write(f"{self._line(False)}, {now - self.start:.0f} s\n")
        else:
            return
        sys.stderr.flush()

    def close(self) -> None:
        now = time.perf_counter()
        if self.silent:
            return
        if self.enabled:
            self._draw(now)
            sys.stderr.write("\n")
        else:
            sys.stderr.write(f"{self._line(False)}, {now - self.start:.1f} s\n")
        sys.stderr.flush()
