"""``densetnt convert``: dataset files -> one ``densetnt.scene/1`` file per scenario, in parallel."""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import dataclass, field
from pathlib import Path

from densetnt_rt.errors import DenseTNTError
from densetnt_rt.scene import save_scene

READERS = ("waymo", "av2")


@dataclass
class FileResult:
    """What converting one input file produced."""

    source: str
    written: list[str] = field(default_factory=list)
    tracks: int = 0
    targets: int = 0
    error: str | None = None
    notes: list[str] = field(default_factory=list)


def _reader(kind: str):
    if kind == "waymo":
        from densetnt_rt.readers import waymo

        return waymo
    if kind == "av2":
        from densetnt_rt.readers import av2

        return av2
    raise ValueError(f"unknown dataset {kind!r}")


def convert_file(kind: str, path: Path, out_dir: Path, suffix: str) -> FileResult:
    """Convert every scenario of one input; a bad record stops this file only, keeping what was written."""
    res = FileResult(source=str(path))
    dropped = None
    if kind == "waymo":
        from densetnt_rt.readers.waymo.dropped import Dropped

        dropped = Dropped()
    scenes = _reader(kind).read_file(path, dropped) if dropped is not None else _reader(kind).read_file(path)
    try:
        for scene in scenes:
            out = out_dir / f"{scene.scenario_id}{suffix}"
            save_scene(scene, out)
            res.written.append(str(out))
            res.tracks += len(scene.tracks)
            res.targets += len(scene.targets)
    except DenseTNTError as e:
        res.error = str(e)
    except (OSError, ValueError) as e:  # a reader that met something its checks did not anticipate
        res.error = f"{path}: {type(e).__name__}: {e}"
    if dropped is not None and dropped.total():
        res.notes.append(f"{path}: left out {dropped.describe()}")
    return res


def _convert_star(args) -> FileResult:
    return convert_file(*args)


def find_inputs(kind: str, inputs: list[str]) -> list[Path]:
    return _reader(kind).find_inputs([Path(p) for p in inputs])


def run_convert(
    kind: str, inputs: list[Path], out_dir: Path, workers: int, suffix: str, progress
) -> tuple[list[FileResult], float]:
    """Convert ``inputs`` with ``workers`` processes, calling ``progress(result)`` after each file."""
    start = time.perf_counter()
    jobs = [(kind, p, out_dir, suffix) for p in inputs]
    results = []
    if workers <= 1 or len(jobs) <= 1:
        for job in jobs:
            results.append(_convert_star(job))
            progress(results[-1])
    else:
        with mp.get_context("spawn").Pool(workers) as pool:
            for r in pool.imap(_convert_star, jobs):
                results.append(r)
                progress(r)
    return results, time.perf_counter() - start
