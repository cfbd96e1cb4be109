"""``densetnt synth``: write synthetic scenes (deterministic per seed) as scene files, in parallel."""

from __future__ import annotations

import multiprocessing as mp
import time
from pathlib import Path

import click

from densetnt_rt.progress import Progress
from densetnt_rt.scene import save_scene


def _one(args: tuple[int, str, str | None, dict]) -> tuple[int, int]:
    from densetnt.synth import SynthConfig, generate_scene

    seed, out_dir, target_type, cfg = args
    scene = generate_scene(seed, SynthConfig.from_dict(cfg), target_type)
    save_scene(scene, Path(out_dir) / f"synth-{seed:08d}.json.gz")
    return len(scene.tracks), len(scene.targets)


@click.command()
@click.option("-n", "count", type=click.IntRange(1), required=True, help="Number of scenes.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the first scene (then +1, +2, ...).")
@click.option("-o", "--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
@click.option(
    "--target-type",
    type=click.Choice(["vehicle", "pedestrian", "cyclist"]),
    help="Make sure every scene has a target of this type.",
)
@click.option("--workers", default=1, show_default=True, type=click.IntRange(1, 64), help="Worker processes.")
def command(count: int, seed: int, out_dir: str, target_type: str | None, workers: int) -> None:
    """Generate N synthetic scenes (Waymo layout: 91 steps at 10 Hz, current index 10) into OUT."""
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    jobs = [(seed + k, out_dir, target_type, {}) for k in range(count)]
    start = time.perf_counter()
    bar = Progress(jobs, "generating", unit="scenes")
    tracks = targets = 0
    if workers == 1:
        results = map(_one, jobs)
        pool = None
    else:
        pool = mp.get_context("spawn").Pool(workers)
        results = pool.imap(_one, jobs, chunksize=4)
    try:
        for n_tracks, n_targets in results:
            tracks += n_tracks
            targets += n_targets
            bar.advance()
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    bar.close()
    elapsed = time.perf_counter() - start
    click.echo(
        f"wrote {count} scenes ({tracks} tracks, {targets} targets) to {out_dir} in {elapsed:.1f} s "
        f"({count / max(elapsed, 1e-9):.1f} scenes/s)"
    )
