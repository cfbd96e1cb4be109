"""``densetnt eval MODEL --data DIR``: a training checkpoint (torch backend) or an exported bundle / pack
(onnxruntime) through the runtime pipeline on scene files -> the metrics of each scene's own benchmark as a table
and JSON: Waymo metrics per agent type (the paper's Table 3 layout; minADE over the challenge's 2 Hz points) on
Waymo and synthetic scenes, the Argoverse 2 single-agent metrics (focal track, 6 s, K = 6) on Argoverse scenes.
``--workers N`` splits the scenes over N processes and merges the metrics exactly
(:mod:`densetnt.train.eval_workers`)."""

from __future__ import annotations

import json
import time
from functools import partial
from pathlib import Path

import click

from densetnt_rt.errors import DenseTNTError

KEYS = (
    "minADE@3s",
    "minFDE@3s",
    "MR@3s",
    "minADE@5s",
    "minFDE@5s",
    "MR@5s",
    "minADE@8s",
    "minFDE@8s",
    "MR@8s",
    "minADE",
    "minFDE",
    "MR",
    "mAP",
)


@click.command("eval")
@click.argument("model", type=click.Path(exists=True))
@click.option(
    "--data",
    "data",
    multiple=True,
    required=True,
    type=click.Path(exists=True),
    help="Scene file, Waymo TFRecord, Argoverse 2 folder, or a folder of them (repeatable); every target of an "
    "evaluated agent type is scored.",
)
@click.option(
    "--agent-type",
    "agent_types",
    multiple=True,
    type=click.Choice(["vehicle", "pedestrian", "cyclist"]),
    help="Evaluate only these types [every type the model has].",
)
@click.option("--max-scenes", type=click.IntRange(1), help="Evaluate only the first N scenes.")
@click.option("--k", type=click.IntRange(1), help="Modes per target [the decode config's, 6].")
@click.option("--goals-per-stage", type=click.IntRange(1), help="Goals kept by NMS at each stage [6].")
@click.option(
    "--set", "sets", multiple=True, metavar="KEY=VALUE", help="DecodeConfig override, e.g. nms_radius_m=[2,3,5]."
)
@click.option("--device", default="cpu", show_default=True, help="cpu or cuda[:N] (checkpoints only).")
@click.option("--threads", type=click.IntRange(1), default=2, show_default=True, help="CPU threads of each process.")
@click.option(
    "--workers",
    type=click.IntRange(1),
    default=1,
    show_default=True,
    help="Processes the scenes are split over (each with --threads threads); metrics merge exactly.",
)
@click.option("-o", "--out", "out_path", type=click.Path(dir_okay=False), help="Write the metrics as JSON here.")
def command(model, data, agent_types, max_scenes, k, goals_per_stage, sets, device, threads, workers, out_path) -> None:
    """Decode every target of the model's agent types in the --data scenes and score it (MODEL: a checkpoint
    .pt file, a bundle folder or a pack folder)."""
    from densetnt.train.eval_workers import evaluate_chunks, make_chunks
    from densetnt.train.evaluation import load_eval_predictor
    from densetnt_rt.atomic import atomic_write_text
    from densetnt_rt.progress import Progress
    from densetnt_rt.readers.inputs import find_inputs_under

    extra = [f"k={k}"] * (k is not None) + [f"goals_per_stage={goals_per_stage}"] * (goals_per_stage is not None)
    overrides = extra + list(sets)
    # every process keeps --threads: more threads than cores fill the gaps of the other process's numpy work
    # (200 scenes, 2 cores: 2 workers x 2 threads about 30 s, x 1 thread 34 s), and equal thread counts give the
    # single process's numbers exactly
    per_worker = threads
    try:
        predictor, backend = load_eval_predictor(model, overrides, device, per_worker)
        types = list(agent_types) or list(predictor.models)
        missing = [t for t in types if t not in predictor.models]
        if missing:
            raise click.ClickException(f"{model}: has no {'/'.join(missing)} model (it has {sorted(predictor.models)})")
        decode = {t: predictor.models[t].decode.to_dict() for t in types}
        del predictor  # each worker loads its own
        chunks = make_chunks([p for d in data for p in find_inputs_under(d)], max_scenes, workers)
        n_scenes = sum(c.stop - c.start for c in chunks)
        start = time.perf_counter()
        bar = Progress([], "eval", total=n_scenes, unit="scenes")
        load = partial(load_predictor, model, overrides, device, per_worker)
        table, counts, av2_row, av2_n, n_av2 = evaluate_chunks(chunks, load, types, workers, bar.advance, per_worker)
        bar.close()
    except (DenseTNTError, ValueError, FileNotFoundError) as e:
        raise click.ClickException(str(e)) from None
    elapsed = time.perf_counter() - start
    n = sum(counts.values()) + av2_n
    report = {
        "model": str(model),
        "backend": backend,
        "scenes": n_scenes,
        "workers": workers,
        "targets": counts,
        "seconds": elapsed,
        "decode": decode,
        "metrics": table,
    }
    if n_av2 < n_scenes:
        click.echo(render_table(table, counts))
    if n_av2:
        report["argoverse2"] = {"focal_tracks": av2_n, **av2_row}
        click.echo(
            f"Argoverse 2 (focal tracks with a full 6 s future, K = 6): {av2_n} of {n_av2} scenes; "
            + ", ".join(f"{k} {v:.3f}" for k, v in av2_row.items())
        )
    click.echo(
        f"{n} targets ({', '.join(f'{c} {t}' for t, c in counts.items())}) in {n_scenes} scenes, "
        f"{backend} backend, {workers} worker{'s' * (workers > 1)} x {per_worker} thread"
        f"{'s' * (per_worker > 1)}, {elapsed:.1f} s ({n / max(elapsed, 1e-9):.2f} targets/s)"
    )
    if out_path:
        atomic_write_text(out_path, json.dumps(report, indent=2, default=float) + "\n")
        click.echo(f"wrote {Path(out_path)}")


def load_predictor(model: str, overrides: list[str], device: str, threads: int):
    """The predictor of ``densetnt eval`` (module level, so worker processes can be handed it)."""
    from densetnt.train.evaluation import load_eval_predictor

    return load_eval_predictor(model, overrides, device, threads)[0]


def render_table(table: dict[str, dict[str, float]], counts: dict[str, int]) -> str:
    """One row per agent type (and the mean over types), one column per metric."""
    keys = [k for k in KEYS if any(k in row for row in table.values())]
    lines = [f"{'type':<11s}{'targets':>8s}" + "".join(f"{k:>11s}" for k in keys)]
    for name, row in table.items():
        n = counts.get(name, sum(counts.values()))
        lines.append(f"{name:<11s}{n:>8d}" + "".join(f"{row.get(k, float('nan')):>11.3f}" for k in keys))
    return "\n".join(lines)
