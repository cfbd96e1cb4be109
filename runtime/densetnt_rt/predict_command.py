"""``densetnt-rt predict``: scene files -> one JSON line per scenario (+ optional pictures), in this process or
in worker processes (each with its own model sessions), written in input order."""

from __future__ import annotations

import contextlib
import json
import multiprocessing
import sys
import time
from collections.abc import Iterator, Mapping
from pathlib import Path

import click

from densetnt_rt.atomic import atomic_open
from densetnt_rt.errors import DenseTNTError
from densetnt_rt.predictor import DT_TOLERANCE, off_rate, other_rate
from densetnt_rt.progress import Progress

_WORKER: dict = {}


def run_predict(
    files: list[Path],
    model: str | None,
    out: Path | None,
    plot_dir: Path | None,
    threads: int,
    k: int | None,
    workers: int = 1,
    provider: str = "cpu",
) -> int:
    """Predict every scene of every input (scene file, Waymo TFRecord, Argoverse 2 folder); a bad input is
    reported and skipped whole. Returns the number of failed inputs. ``out`` None writes the JSON lines to stdout
    (and the summary to stderr)."""
    failed = targets = scenes = off_rate = resampled = 0
    start = time.perf_counter()
    bar = Progress(files, "predicting", unit="inputs")
    with _output(out) as f:
        for _path, lines, error in _results(bar, model, plot_dir, threads, k, workers, provider):
            if error is not None:
                click.echo(f"error: {error}", err=True)
                failed += 1
                continue
            for line, n, jittered, was_resampled in lines:
                targets += n
                scenes += 1
                off_rate += jittered
                resampled += was_resampled
                f.write(line + "\n")
            bar.note = f"{targets} targets"
    elapsed = time.perf_counter() - start
    click.echo(
        f"predicted {targets} targets in {scenes} scenes in {elapsed:.2f} s ({targets / max(elapsed, 1e-9):.1f} "
        f"targets/s, {workers} worker{'s' * (workers > 1)}); {failed} inputs failed"
        + (
            f"; {off_rate} scenes with a mean step within {DT_TOLERANCE:.0%} of the model's (predicted at it)"
            if off_rate
            else ""
        )
        + (f"; {resampled} scenes at another rate resampled to the model's step" if resampled else "")
        + (f"; predictions in {out}" if out is not None else "")
        + (f", pictures in {plot_dir}" if plot_dir else ""),
        err=out is None,
    )
    return failed


@contextlib.contextmanager
def _output(out: Path | None):
    """The atomic output file, or stdout (lines as they come) for None."""
    if out is None:
        yield sys.stdout
        sys.stdout.flush()
        return
    with atomic_open(out, "w") as f:
        yield f


def _results(files, model, plot_dir, threads, k, workers, provider) -> Iterator[tuple[Path, list, str | None]]:
    """(path, [(JSON line, targets, predicted at a rate within DT_TOLERANCE of the scene's, resampled from another
    rate) per scene], error) per input, in input order."""
    if workers <= 1:
        _init_worker(model, plot_dir, threads, k, provider)
        yield from map(_predict_file, files)
        return
    # a model that fails to load fails here, in the parent, with its one-line error
    from densetnt_rt.predictor import Predictor

    Predictor.load(model, threads=1, k=k, provider=provider)
    with multiprocessing.get_context("spawn").Pool(
        workers, _init_worker, (model, plot_dir, threads, k, provider)
    ) as pool:
        yield from pool.imap(_predict_file, files, chunksize=1)


def _init_worker(model, plot_dir, threads, k, provider="cpu") -> None:
    from densetnt_rt.predictor import Predictor

    predictor = Predictor.load(model, threads=threads, k=k, provider=provider)
    _WORKER.update(
        predictor=predictor, plot_dir=plot_dir, info={t: _model_info(s.info) for t, s in predictor.models.items()}
    )


def _predict_file(path: Path) -> tuple[Path, list[tuple[str, int, bool, bool]], str | None]:
    from densetnt_rt.plot import plot_target
    from densetnt_rt.predictions import prediction_record
    from densetnt_rt.readers.inputs import read_input

    predictor, lines = _WORKER["predictor"], []
    try:
        for scene in read_input(path):
            preds = predictor.predict(scene, str(path))
            if _WORKER["plot_dir"] is not None:
                for p in preds:
                    plot_target(scene, p, _WORKER["plot_dir"] / f"{scene.scenario_id}_{p.track_id}.png")
            record = prediction_record(scene.scenario_id, preds, _WORKER["info"])
            jittered = any(off_rate(scene, s.dt_s) for s in predictor.models.values())
            resampled = any(other_rate(scene, s.dt_s) for s in predictor.models.values())
            lines.append((json.dumps(record, separators=(",", ":")), len(preds), jittered, resampled))
    except DenseTNTError as e:
        return path, [], str(e)
    return path, lines, None


def _model_info(raw: Mapping) -> dict:
    """Provenance of one bundle for every predictions line: what model, which weights, which software."""
    from densetnt_rt import __version__

    return {
        "agent_type": raw.get("agent_type"),
        "model_id": raw.get("model_id"),
        "schema": raw.get("schema"),
        "weights_sha256": (raw.get("weights") or {}).get("sha256"),
        "parameters": (raw.get("weights") or {}).get("parameters"),
        "exported_by": (raw.get("producer") or {}).get("densetnt"),
        "runtime": __version__,
        "horizons_s": raw.get("horizons_s"),
        "dt_s": raw.get("dt_s"),
    }
