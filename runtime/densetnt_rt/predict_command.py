"""``densetnt-rt predict``: scene files -> one JSON line per scenario (+ optional pictures), in this process or
in worker processes (each with its own model sessions), written in input order."""

from __future__ import annotations

import json
import multiprocessing
import time
from collections.abc import Iterator
from pathlib import Path

import click

from densetnt_rt.atomic import atomic_open
from densetnt_rt.errors import DenseTNTError
from densetnt_rt.progress import Progress

_WORKER: dict = {}


def run_predict(files: list[Path], model: str | None, out: Path, plot_dir: Path | None, threads: int,
                k: int | None, workers: int = 1) -> int:
    """Predict every file; bad ones are reported and skipped. Returns the number of failed files."""
    failed = targets = 0
    start = time.perf_counter()
    bar = Progress(files, "predicting", unit="scenes")
    with atomic_open(out, "w") as f:
        for path, line, n, error in _results(bar, model, plot_dir, threads, k, workers):
            if error is not None:
                click.echo(f"error: {error}", err=True)
                failed += 1
                continue
            targets += n
            f.write(line + "\n")
            bar.note = f"{targets} targets"
    elapsed = time.perf_counter() - start
    ok = len(files) - failed
    click.echo(
        f"predicted {targets} targets in {ok} scenes in {elapsed:.2f} s ({targets / max(elapsed, 1e-9):.1f} "
        f"targets/s, {workers} worker{'s' * (workers > 1)}); {failed} scenes failed; predictions in {out}"
        + (f", pictures in {plot_dir}" if plot_dir else "")
    )
    return failed


def _results(files, model, plot_dir, threads, k, workers) -> Iterator[tuple[Path, str | None, int, str | None]]:
    """(path, JSON line, targets, error) per file, in input order."""
    if workers <= 1:
        _init_worker(model, plot_dir, threads, k)
        yield from map(_predict_file, files)
        return
    # a model that fails to load fails here, in the parent, with its one-line error
    from densetnt_rt.predictor import Predictor

    Predictor.load(model, threads=1, k=k)
    with multiprocessing.get_context("spawn").Pool(workers, _init_worker, (model, plot_dir, threads, k)) as pool:
        yield from pool.imap(_predict_file, files, chunksize=1)


def _init_worker(model, plot_dir, threads, k) -> None:
    from densetnt_rt.predictor import Predictor

    predictor = Predictor.load(model, threads=threads, k=k)
    _WORKER.update(predictor=predictor, plot_dir=plot_dir,
                   info={t: _model_info(s.info) for t, s in predictor.models.items()})


def _predict_file(path: Path) -> tuple[Path, str | None, int, str | None]:
    from densetnt_rt.plot import plot_target
    from densetnt_rt.predictions import prediction_record
    from densetnt_rt.scene import load_scene

    try:
        scene = load_scene(path)
        preds = _WORKER["predictor"].predict(scene, str(path))
        if _WORKER["plot_dir"] is not None:
            for p in preds:
                plot_target(scene, p, _WORKER["plot_dir"] / f"{scene.scenario_id}_{p.track_id}.png")
    except DenseTNTError as e:
        return path, None, 0, str(e)
    record = prediction_record(scene.scenario_id, preds, _WORKER["info"])
    return path, json.dumps(record, separators=(",", ":")), len(preds), None


def _model_info(raw: dict) -> dict:
    return {k: raw.get(k) for k in ("agent_type", "package_version", "schema", "name", "trained_on") if k in raw}
