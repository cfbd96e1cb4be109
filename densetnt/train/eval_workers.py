"""``densetnt eval --workers N``: the scenes split over N processes, the metrics merged exactly.

Work is a list of chunks of consecutive records of one input (a TFRecord's records, or one scene file / Argoverse 2
folder), 16 per worker so uneven scenes balance. Each worker loads the model once and scores its chunks
into a :class:`~densetnt_rt.metrics.aggregate.RecordingAccumulator`; the main process replays every scene's
records in input order into one accumulator, so the table equals a single process's bit for bit (float sums in
the same order). One worker runs the same code in the calling process.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from densetnt_rt.evaluation import av2_row, av2_summary, score_scene
from densetnt_rt.metrics import MetricAccumulator
from densetnt_rt.metrics.aggregate import RecordingAccumulator
from densetnt_rt.readers.inputs import iter_input, kind

# chunks of work per process: a process that drew slow scenes hands the rest to the others (16: the last chunk
# of 200 synthetic scenes on 2 workers takes about a second)
CHUNKS_PER_WORKER = 16


@dataclass(frozen=True)
class Chunk:
    """Records ``start <= r < stop`` of input ``index`` (``path``)."""

    index: int
    path: Path
    start: int
    stop: int


@dataclass
class SceneResult:
    """What one scene added: its metric records, targets per type, and its Argoverse 2 row (AV2 scenes)."""

    key: tuple[int, int]
    records: list[tuple]
    counts: dict[str, int]
    av2: tuple[float, float, float, float] | None = None
    is_av2: bool = False


def scene_counts(inputs: list[Path]) -> list[int]:
    """Scenes per input: a TFRecord's records (counted from its length headers), else 1."""
    from densetnt_rt.readers.waymo.tfrecord import count_records

    return [count_records(p) if kind(p) == "waymo" else 1 for p in inputs]


def make_chunks(inputs: list[Path], max_scenes: int | None, workers: int) -> list[Chunk]:
    """The first ``max_scenes`` scenes of ``inputs`` (in order) as chunks of about total / (16 x workers)."""
    counts = scene_counts(inputs)
    left = sum(counts) if max_scenes is None else min(max_scenes, sum(counts))
    size = max(1, -(-left // (CHUNKS_PER_WORKER * workers)))
    chunks = []
    for i, (path, n) in enumerate(zip(inputs, counts, strict=True)):
        n = min(n, left)
        chunks += [Chunk(i, path, a, min(a + size, n)) for a in range(0, n, size)]
        left -= n
        if left <= 0:
            break
    return chunks


THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
_STATE: dict = {}


def _init(load: Callable, types: list[str]) -> None:
    _STATE["predictor"], _STATE["types"] = load(), types


def score_chunk(chunk: Chunk) -> list[SceneResult]:
    predictor, types = _STATE["predictor"], _STATE["types"]
    out = []
    for record, scene in iter_input(chunk.path, chunk.start, chunk.stop):
        key = (chunk.index, record)
        if (scene.source or "").startswith("av2"):
            out.append(SceneResult(key, [], {}, av2_row(predictor, scene), is_av2=True))
            continue
        acc = RecordingAccumulator()
        counts = score_scene(acc, predictor, scene, types)
        out.append(SceneResult(key, acc.records, counts))
    return out


@contextlib.contextmanager
def _thread_env(threads: int):
    """Thread-count variables for worker processes started inside (their numpy / OpenMP read them at import)."""
    saved = {k: os.environ.get(k) for k in THREAD_VARS}
    os.environ.update(dict.fromkeys(THREAD_VARS, str(threads)))
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def evaluate_chunks(
    chunks: list[Chunk],
    load: Callable,
    types: list[str],
    workers: int,
    progress: Callable[[int], None],
    threads_per_worker: int = 1,
) -> tuple[dict, dict[str, int], dict[str, float], int, int]:
    """(Waymo-style table, targets per type, Argoverse 2 row, its focal-track count, AV2 scenes) of the chunks,
    scored by ``workers`` processes that each build their predictor with ``load()`` (picklable)."""
    results: list[SceneResult] = []
    if workers <= 1:
        _init(load, types)
        for c in chunks:
            results += score_chunk(c)
            progress(c.stop - c.start)
    else:
        with (
            _thread_env(threads_per_worker),
            mp.get_context("spawn").Pool(workers, initializer=_init, initargs=(load, types)) as pool,
        ):
            for part in pool.imap_unordered(score_chunk, chunks):
                results += part
                progress(len(part))
    results.sort(key=lambda r: r.key)
    acc = MetricAccumulator()
    counts = dict.fromkeys(types, 0)
    av2_rows = []
    for r in results:
        RecordingAccumulator.replay_records(r.records, acc)
        for t, n in r.counts.items():
            counts[t] += n
        if r.av2 is not None:
            av2_rows.append(r.av2)
    n_av2 = sum(r.is_av2 for r in results)
    table = acc.compute() if n_av2 < len(results) else {}
    return table, counts, av2_summary(av2_rows), len(av2_rows), n_av2
