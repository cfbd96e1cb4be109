"""``densetnt synth``: write synthetic scenes (deterministic per seed), in parallel, as scene files or as Waymo
Open Motion ``Scenario`` TFRecords (several scenes per file, named like the dataset's shards)."""

from __future__ import annotations

import multiprocessing as mp
import time
from pathlib import Path

import click

from densetnt_rt.progress import Progress
from densetnt_rt.scene import save_scene

FORMATS = ("scene", "waymo")


def _scenes(seeds: list[int], target_type: str | None, cfg: dict):
    from densetnt.synth import SynthConfig, generate_scene

    config = SynthConfig.from_dict(cfg)
    return [generate_scene(seed, config, target_type) for seed in seeds]


def _one(args: tuple[list[int], str, str | None, dict, str, str]) -> tuple[int, int, int]:
    """Write one job (a scene file per seed, or one TFRecord of all seeds); (scenes, tracks, targets)."""
    seeds, out_dir, target_type, cfg, fmt, name = args
    scenes = _scenes(seeds, target_type, cfg)
    if fmt == "waymo":
        from densetnt.writers.waymo import write_scenarios

        write_scenarios(Path(out_dir) / name, scenes)
    else:
        for seed, scene in zip(seeds, scenes, strict=True):
            save_scene(scene, Path(out_dir) / f"synth-{seed:08d}.json.gz")
    return len(scenes), sum(len(s.tracks) for s in scenes), sum(len(s.targets) for s in scenes)


def jobs_for(count: int, seed: int, fmt: str, per_file: int) -> list[tuple[list[int], str]]:
    """(seeds, TFRecord name) per job: one seed per job for scene files, ``per_file`` seeds per TFRecord shard
    ``synth.tfrecord-00000-of-00080`` (the Waymo dataset's naming)."""
    seeds = list(range(seed, seed + count))
    if fmt != "waymo":
        return [([s], "") for s in seeds]
    chunks = [seeds[i : i + per_file] for i in range(0, count, per_file)]
    return [(c, f"synth.tfrecord-{k:05d}-of-{len(chunks):05d}") for k, c in enumerate(chunks)]


@click.command()
@click.option("-n", "count", type=click.IntRange(1), required=True, help="Number of scenes.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the first scene (then +1, +2, ...).")
@click.option("-o", "--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
@click.option(
    "--target-type",
    type=click.Choice(["vehicle", "pedestrian", "cyclist"]),
    help="Make sure every scene has a target of this type.",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(FORMATS),
    default="scene",
    show_default=True,
    help="scene: one densetnt.scene/1 .json.gz per scene; waymo: Scenario TFRecords (as the Waymo dataset).",
)
@click.option(
    "--scenes-per-file", type=click.IntRange(1), default=25, show_default=True, help="Scenes per TFRecord (waymo)."
)
@click.option("--workers", default=1, show_default=True, type=click.IntRange(1, 64), help="Worker processes.")
def command(
    count: int, seed: int, out_dir: str, target_type: str | None, fmt: str, scenes_per_file: int, workers: int
) -> None:
    """Generate N synthetic scenes (Waymo layout: 91 steps at 10 Hz, current index 10) into OUT."""
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    jobs = [(seeds, out_dir, target_type, {}, fmt, name) for seeds, name in jobs_for(count, seed, fmt, scenes_per_file)]
    start = time.perf_counter()
    bar = Progress([], "generating", total=count, unit="scenes")
    tracks = targets = 0
    pool = None if workers == 1 else mp.get_context("spawn").Pool(workers)
    results = map(_one, jobs) if pool is None else pool.imap(_one, jobs, chunksize=1 if fmt == "waymo" else 4)
    try:
        for n_scenes, n_tracks, n_targets in results:
            tracks += n_tracks
            targets += n_targets
            bar.advance(n_scenes)
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    bar.close()
    elapsed = time.perf_counter() - start
    files = f" in {len(jobs)} TFRecord files" if fmt == "waymo" else ""
    click.echo(
        f"wrote {count} scenes ({tracks} tracks, {targets} targets){files} to {out_dir} in {elapsed:.1f} s "
        f"({count / max(elapsed, 1e-9):.1f} scenes/s)"
    )
