"""The ``densetnt`` command: convert datasets, generate synthetic scenes, train, evaluate (and export, when the
``densetnt-export`` package is installed)."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from densetnt_rt.progress import Progress

PLUGIN_GROUP = "densetnt.commands"  # entry points of installed packages that add commands (densetnt-export: export)


def _plugins() -> dict:
    """{name: entry point} of the commands other installed packages register under PLUGIN_GROUP."""
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=PLUGIN_GROUP)}


class _Commands(click.Group):
    """This package's commands plus the registered ones, each loaded only when it is asked for: ``densetnt
    export`` comes from ``densetnt-export``, which depends on this package, not the other way round."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(super().list_commands(ctx)) | set(_plugins()))

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        cmd = super().get_command(ctx, name)
        if cmd is None and name in (plugins := _plugins()):
            cmd = plugins[name].load()
        return cmd


@click.group(cls=_Commands, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="densetnt")
def main() -> None:
    """DenseTNT motion prediction: data, training, evaluation and export."""


@main.command()
@click.option("--from", "kind", type=click.Choice(["waymo", "av2"]), required=True, help="Dataset format.")
@click.argument("inputs", nargs=-1, required=True, type=click.Path(exists=True))
@click.option("-o", "--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
@click.option("--workers", default=1, show_default=True, type=click.IntRange(1, 64), help="Worker processes.")
@click.option("--gzip/--no-gzip", default=True, show_default=True, help="Write .json.gz (else .json).")
def convert(kind: str, inputs: tuple[str, ...], out_dir: str, workers: int, gzip: bool) -> None:
    """Convert Waymo TFRecords or Argoverse 2 scenario folders into densetnt.scene/1 files."""
    from densetnt.convert import find_inputs, run_convert

    try:
        files = find_inputs(kind, list(inputs))
    except Exception as e:  # noqa: BLE001 - any failure to list inputs is the user's path problem
        raise click.ClickException(str(e)) from None
    if not files:
        raise click.ClickException(f"no {kind} inputs found in {', '.join(inputs)}")
    bar = Progress(files, "converting", unit="files")
    errors: list[str] = []

    def on_file(res) -> None:
        for note in res.notes:
            click.echo(f"note: {note}", err=True)
        if res.error:
            errors.append(res.error)
            click.echo(f"error: {res.error}", err=True)
        bar.advance()

    results, elapsed = run_convert(kind, files, Path(out_dir), workers, ".json.gz" if gzip else ".json", on_file)
    bar.close()
    scenes = sum(len(r.written) for r in results)
    tracks = sum(r.tracks for r in results)
    targets = sum(r.targets for r in results)
    click.echo(
        f"converted {scenes} scenes ({tracks} tracks, {targets} targets) from {len(files)} inputs into {out_dir} "
        f"in {elapsed:.2f} s ({scenes / max(elapsed, 1e-9):.1f} scenes/s); {len(errors)} inputs failed"
    )
    if errors:
        sys.exit(1)


def _register_commands() -> None:
    """Commands that live in their own modules (synthetic data, training, evaluation)."""
    from densetnt.commands import evaluate, synth, train

    main.add_command(synth.command, "synth")
    main.add_command(train.command, "train")
    main.add_command(evaluate.command, "eval")


_register_commands()
