"""Optional per-stage wall-clock timing of a prediction, for the latency benchmark. The predictor and the
decoder call ``timer.stage(name)`` around each step; the default :data:`NO_TIMER` does nothing. Targets predicted
side by side on several threads add up their stages' times (so stages can sum to more than the wall clock)."""

from __future__ import annotations

import threading
import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext


class StageTimer:
    """``with timer.stage("encoder"): ...`` adds the block's seconds to ``seconds["encoder"]``."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self._lock = threading.Lock()

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        start = time.perf_counter()
        try:
            yield
        finally:
            with self._lock:
                self.seconds[name] += time.perf_counter() - start

    def reset(self) -> None:
        self.seconds = defaultdict(float)


class _NoTimer:
    def stage(self, name: str):
        return nullcontext()


NO_TIMER = _NoTimer()
