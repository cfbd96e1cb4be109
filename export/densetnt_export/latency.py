"""Per-call latency of the graphs on two backends, replaying recorded calls (report only, nothing asserted)."""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence

import numpy as np

from densetnt_export.recording import GraphCall, run_call
from densetnt_rt.backend import Backend


def call_latency_ms(
    backends: Mapping[str, Backend], calls: Sequence[GraphCall], repeats: int = 10
) -> dict[str, dict[str, float]]:
    """``{graph: {backend name: ms}}``: the median over ``repeats`` runs (after one warm-up run) of each
    recorded call, averaged over the calls of that graph."""
    per: dict[str, dict[str, list[float]]] = {}
    for call in calls:
        for name, backend in backends.items():
            run_call(backend, call.graph, call.inputs)  # warm-up
            times = []
            for _ in range(repeats):
                start = time.perf_counter()
                run_call(backend, call.graph, call.inputs)
                times.append((time.perf_counter() - start) * 1e3)
            per.setdefault(call.graph, {}).setdefault(name, []).append(float(np.median(times)))
    return {g: {b: float(np.mean(v)) for b, v in d.items()} for g, d in per.items()}
