"""The ``densetnt-rt`` command."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from densetnt_rt.errors import DenseTNTError
from densetnt_rt.progress import Progress

SCENE_SUFFIXES = (".json", ".json.gz")


def find_scene_files(paths: tuple[str, ...]) -> list[Path]:
    """Files as given; folders expanded (not recursively) to their ``*.json`` / ``*.json.gz`` files, sorted."""
    out: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            out += sorted(f for f in p.iterdir() if f.name.endswith(SCENE_SUFFIXES))
        else:
            out.append(p)
    return out


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="densetnt-rt")
def main() -> None:
    """DenseTNT motion prediction on a CPU (numpy + onnxruntime)."""


@main.command()
@click.argument("scenes", nargs=-1, required=True, type=click.Path(exists=True))
def summary(scenes: tuple[str, ...]) -> None:
    """Vectorise SCENES (files or folders) and print what the model sees for each target."""
    from densetnt_rt.scene import load_scene
    from densetnt_rt.summary import summarise_scene
    from densetnt_rt.vectorise import VectoriserConfig

    files = find_scene_files(scenes)
    if not files:
        raise click.ClickException(f"no scene files (*.json, *.json.gz) in {', '.join(scenes)}")
    cfg = VectoriserConfig()
    rows, failed, total_ms = [], 0, 0.0
    for f in Progress(files, "vectorising", unit="scenes"):
        try:
            summ, ms = summarise_scene(load_scene(f), cfg)
        except DenseTNTError as e:
            click.echo(f"error: {e}", err=True)
            failed += 1
            continue
        rows += summ
        total_ms += ms
    click.echo(f"{'scenario':<24} {'track':>8} {'type':<10} {'agents':>6} {'map segs':>8} {'vectors':>7} {'goals':>6}")
    for r in rows:
        fb = "  (fallback goals)" if r.fallback else ""
        click.echo(
            f"{r.scenario_id[:24]:<24} {r.track_id[:8]:>8} {r.agent_type:<10} {r.agents:>6} {r.map_segments:>8} "
            f"{r.vectors:>7} {r.goals:>6}{fb}"
        )
    ok = len(files) - failed
    click.echo(
        f"{ok} scenes, {len(rows)} targets vectorised in {total_ms:.1f} ms "
        f"({total_ms / max(len(rows), 1):.2f} ms per target); {failed} scenes failed"
    )
    if failed:
        sys.exit(1)
