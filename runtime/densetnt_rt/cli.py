"""The ``densetnt-rt`` command."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from densetnt_rt.errors import DenseTNTError
from densetnt_rt.progress import Progress
from densetnt_rt.readers.inputs import find_inputs

NO_INPUTS = "no scene files (*.json, *.json.gz), Waymo TFRecords (*.tfrecord*) or Argoverse 2 scenario folders in"


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="densetnt-rt")
def main() -> None:
    """DenseTNT motion prediction on a CPU (numpy + onnxruntime)."""


@main.command()
@click.argument("scenes", nargs=-1, required=True, type=click.Path(exists=True))
def summary(scenes: tuple[str, ...]) -> None:
    """Vectorise SCENES (files or folders) and print what the model sees for each target."""
    from densetnt_rt.readers.inputs import read_input
    from densetnt_rt.summary import summarise_scene
    from densetnt_rt.vectorise import VectoriserConfig

    files = find_inputs(scenes)
    if not files:
        raise click.ClickException(f"{NO_INPUTS} {', '.join(scenes)}")
    cfg = VectoriserConfig()
    rows, failed, total_ms = [], 0, 0.0
    for f in Progress(files, "vectorising", unit="inputs"):
        try:
            summaries = [summarise_scene(s, cfg) for s in read_input(f)]
        except DenseTNTError as e:
            click.echo(f"error: {e}", err=True)
            failed += 1
            continue
        for summ, ms in summaries:
            rows += summ
            total_ms += ms
    click.echo(f"{'scenario':<24} {'track':>8} {'type':<10} {'agents':>6} {'map segs':>8} {'vectors':>7} {'goals':>6}")
    for r in rows:
        fb = "  (fallback goals)" if r.fallback else ""
        click.echo(
            f"{r.scenario_id[:24]:<24} {r.track_id[:8]:>8} {r.agent_type:<10} {r.agents:>6} {r.map_segments:>8} "
            f"{r.vectors:>7} {r.goals:>6}{fb}"
        )
    click.echo(
        f"{len({r.scenario_id for r in rows})} scenes, {len(rows)} targets vectorised in {total_ms:.1f} ms "
        f"({total_ms / max(len(rows), 1):.2f} ms per target); {failed} inputs failed"
    )
    if failed:
        sys.exit(1)


@main.command()
@click.argument("scenes", nargs=-1, required=True, type=click.Path(exists=True))
@click.option("--model", "model", type=click.Path(exists=True), help="A bundle or pack (default: the installed pack).")
@click.option(
    "-o",
    "--out",
    "out",
    required=True,
    type=click.Path(dir_okay=False, allow_dash=True),
    help="Output .jsonl file; - writes the JSON lines to stdout.",
)
@click.option("--plot", "plot_dir", type=click.Path(file_okay=False), help="Write a PNG per target here.")
@click.option("--threads", default=2, show_default=True, type=click.IntRange(1, 256), help="onnxruntime threads.")
@click.option("--k", "k", type=click.IntRange(1, 64), help="Modes per target (default: the model's K).")
@click.option(
    "--workers",
    default=1,
    show_default=True,
    type=click.IntRange(1, 64),
    help="Worker processes, each with its own sessions of --threads threads.",
)
@click.option(
    "--provider",
    default="cpu",
    show_default=True,
    help="onnxruntime execution provider: cpu, cuda, tensorrt, openvino, coreml, dml or a full name.",
)
def predict(scenes, model, out, plot_dir, threads, k, workers, provider) -> None:
    """Predict K trajectories for every target of SCENES (files or folders)."""
    from densetnt_rt.predict_command import run_predict

    files = find_inputs(scenes)
    if not files:
        raise click.ClickException(f"{NO_INPUTS} {', '.join(scenes)}")
    try:
        failed = run_predict(
            files,
            model,
            None if out == "-" else Path(out),
            Path(plot_dir) if plot_dir else None,
            threads,
            k,
            workers,
            provider,
        )
    except DenseTNTError as e:
        raise click.ClickException(str(e)) from None
    if failed:
        sys.exit(1)


@main.command()
@click.option("--model", "model", type=click.Path(exists=True), help="A bundle or pack (default: the installed pack).")
def models(model) -> None:
    """List the installed model bundles (or those of --model)."""
    from densetnt_rt.model.pack import default_pack, find_manifests

    try:
        manifests = find_manifests(Path(model) if model else default_pack())
    except DenseTNTError as e:
        raise click.ClickException(str(e)) from None
    for m in manifests:
        d = m.decode
        click.echo(
            f"{m.agent_type:<10} {m.folder}  horizons {list(m.horizons_s)} s, {m.future_steps} steps at {m.dt_s} s, "
            f"K={d.k}, N={d.goals_per_stage}, goals {m.goals.mode} every {m.goals.spacing_m} m"
        )


@main.command()
@click.argument("predictions", type=click.Path(exists=True, dir_okay=False))
@click.option(
    "--format",
    "fmt",
    required=True,
    type=click.Choice(["waymo", "av2"]),
    help="waymo: MotionChallengeSubmission (binary protobuf); av2: the Argoverse 2 parquet.",
)
@click.option("-o", "--out", "out", required=True, type=click.Path(dir_okay=False), help="The submission file.")
@click.option("--account-name", default="", help="Waymo: the e-mail registered at waymo.com/open.")
@click.option("--method-name", default="densetnt", show_default=True, help="Waymo: unique method name.")
@click.option("--authors", default="", help="Waymo: comma-separated author names.")
@click.option("--affiliation", default="", help="Waymo: affiliation.")
@click.option("--description", default="", help="Waymo: a brief description of the method.")
@click.option("--method-link", default="", help="Waymo: link to a paper or page.")
@click.option(
    "--num-model-parameters",
    default="",
    help="Waymo: e.g. 650K (default: the parameters of the bundles named in the predictions).",
)
def submission(
    predictions,
    fmt,
    out,
    account_name,
    method_name,
    authors,
    affiliation,
    description,
    method_link,
    num_model_parameters,
) -> None:
    """Write a challenge submission from a PREDICTIONS.jsonl of densetnt-rt predict."""
    from densetnt_rt.submission import WaymoMetadata, read_predictions, waymo_submission, write_av2_parquet
    from densetnt_rt.submission.waymo import parameter_count_text

    try:
        scenarios = read_predictions(predictions)
        if fmt == "av2":
            rows = write_av2_parquet(scenarios, out, predictions)
            click.echo(f"wrote {rows} rows ({len(scenarios)} scenarios) to {out}")
            return
        counts = {info.get("model_id"): info.get("parameters") for s in scenarios for info in s.models.values()}
        total = sum(int(c) for c in counts.values() if c)
        meta = WaymoMetadata(
            account_name,
            method_name,
            tuple(a.strip() for a in authors.split(",") if a.strip()),
            affiliation,
            description,
            method_link,
            num_model_parameters or (parameter_count_text(total) if total else ""),
        )
        data = waymo_submission(scenarios, meta, predictions)
    except DenseTNTError as e:
        raise click.ClickException(str(e)) from None
    from densetnt_rt.atomic import atomic_open

    with atomic_open(out, "wb") as f:
        f.write(data)
    click.echo(
        f"wrote {len(scenarios)} scenarios, {sum(len(s.track_ids) for s in scenarios)} objects "
        f"({len(data)} bytes) to {out}"
    )
