"""``densetnt eval``: a training checkpoint through the runtime pipeline on scene files -> Waymo metrics."""

from __future__ import annotations

import json
import time

import click

from densetnt_rt.errors import DenseTNTError


@click.command("eval")
@click.argument("checkpoint", type=click.Path(exists=True, dir_okay=False))
@click.argument("scenes", nargs=-1, required=True, type=click.Path(exists=True))
@click.option("--max-scenes", type=click.IntRange(1), help="Evaluate only the first N scene files.")
@click.option("--k", type=click.IntRange(1), help="Modes per target [the decode config's, 6].")
@click.option("--goals-per-stage", type=click.IntRange(1), help="Goals kept by NMS at each stage [6].")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="DecodeConfig override, e.g. nms_radius_m=[2,3,5].")
@click.option("--device", default="cpu", show_default=True, help="cpu or cuda[:N].")
@click.option("--threads", type=click.IntRange(1), help="torch CPU threads.")
@click.option("-o", "--out", "out_path", type=click.Path(dir_okay=False), help="Write the metrics as JSON here.")
def command(checkpoint, scenes, max_scenes, k, goals_per_stage, sets, device, threads, out_path) -> None:
    """Decode every target of the checkpoint's agent type in SCENES (files or folders) and score it."""
    import torch

    from densetnt_rt.atomic import atomic_write_text
    from densetnt_rt.pipeline import DecodeConfig
    from densetnt_rt.scene import load_scene

    from densetnt.train.cache import find_scene_files
    from densetnt.train.checkpoint import model_from_checkpoint
    from densetnt.train.config import apply_overrides
    from densetnt.train.evaluation import evaluate_scenes
    from densetnt.train.typed import build

    if threads:
        torch.set_num_threads(threads)
    try:
        model, cfg = model_from_checkpoint(checkpoint)
        files = [f for s in scenes for f in find_scene_files(s)][:max_scenes]
        extra = [f"k={k}"] * (k is not None) + [f"goals_per_stage={goals_per_stage}"] * (goals_per_stage is not None)
        decode = build(DecodeConfig, apply_overrides(cfg.decode, extra + list(sets)), "decode")
        start = time.perf_counter()
        row, n = evaluate_scenes(model, (load_scene(f) for f in files), cfg.data, decode, device)
    except (DenseTNTError, ValueError, FileNotFoundError) as e:
        raise click.ClickException(str(e)) from None
    elapsed = time.perf_counter() - start
    report = {"checkpoint": str(checkpoint), "agent_type": cfg.data.agent_type, "scenes": len(files), "targets": n,
              "decode": decode.to_dict(), "seconds": elapsed, "metrics": row}
    for key in sorted(row):
        click.echo(f"{key:>16s} {row[key]:.4f}")
    click.echo(f"{n} {cfg.data.agent_type} targets in {len(files)} scenes in {elapsed:.1f} s "
               f"({n / max(elapsed, 1e-9):.2f} targets/s)")
    if out_path:
        atomic_write_text(out_path, json.dumps(report, indent=2, default=float) + "\n")
