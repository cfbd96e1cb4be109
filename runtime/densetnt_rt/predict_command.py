"""``densetnt-rt predict``: scene files -> one JSON line per scenario (+ optional pictures)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import click

from densetnt_rt.atomic import atomic_open
from densetnt_rt.errors import DenseTNTError
from densetnt_rt.progress import Progress


def run_predict(files: list[Path], model: str | None, out: Path, plot_dir: Path | None, threads: int,
                k: int | None) -> int:
    """Predict every file; bad ones are reported and skipped. Returns the number of failed files."""
    from densetnt_rt.plot import plot_target
    from densetnt_rt.predictions import prediction_record
    from densetnt_rt.predictor import Predictor
    from densetnt_rt.scene import load_scene

    predictor = Predictor.load(model, threads=threads, k=k)
    info = {t: _model_info(s.info) for t, s in predictor.models.items()}
    failed = targets = 0
    start = time.perf_counter()
    bar = Progress(files, "predicting", unit="scenes")
    with atomic_open(out, "w") as f:
        for path in bar:
            try:
                scene = load_scene(path)
                preds = predictor.predict(scene, str(path))
                if plot_dir is not None:
                    for p in preds:
                        plot_target(scene, p, plot_dir / f"{scene.scenario_id}_{p.track_id}.png")
            except DenseTNTError as e:
                click.echo(f"error: {e}", err=True)
                failed += 1
                continue
            targets += len(preds)
            f.write(json.dumps(prediction_record(scene.scenario_id, preds, info), separators=(",", ":")) + "\n")
            bar.note = f"{targets} targets"
    elapsed = time.perf_counter() - start
    ok = len(files) - failed
    click.echo(
        f"predicted {targets} targets in {ok} scenes in {elapsed:.2f} s ({targets / max(elapsed, 1e-9):.1f} "
        f"targets/s); {failed} scenes failed; predictions in {out}" + (f", pictures in {plot_dir}" if plot_dir else "")
    )
    return failed


def _model_info(raw: dict) -> dict:
    return {k: raw.get(k) for k in ("agent_type", "package_version", "schema", "name", "trained_on") if k in raw}
