"""``densetnt export CHECKPOINT -o BUNDLE_DIR``: a training checkpoint -> a checked float32 bundle (int8 does not
pay on the CPUs measured: benchmarks/int8_static.py, docs/decisions.md). CHECKPOINT may also be a bundle folder:
its weights.npz and model.json are exported again with this code (new graphs, the same weights and configs).

The ``densetnt`` CLI finds this command through the ``densetnt.commands`` entry point of this package, so the
training package never imports the export package (dependencies point one way: runtime <- densetnt <- export)."""

from __future__ import annotations

import time
from pathlib import Path

import click

from densetnt_rt.errors import DenseTNTError


def _load_scenes(paths: tuple[str, ...], limit: int) -> list:
    from densetnt.train.cache import find_scene_files
    from densetnt_rt.scene import load_scene

    files = [f for p in paths for f in find_scene_files(p)][:limit]
    return [(f.name, load_scene(f)) for f in files]


def _recorded_scenes() -> list:
    """The real recorded fixtures (densetnt.realdata: ``$DENSETNT_REAL_DATA`` or ../shared/data beside a source
    checkout), when present: one Waymo and one Argoverse 2 scene, always part of the parity check."""
    from densetnt.realdata import real_data_root
    from densetnt_rt.readers import av2, waymo

    root = real_data_root()
    if root is None:
        return []
    out = []
    for name, reader, sub in (("waymo", waymo, "waymo"), ("av2", av2, "av2")):
        folder = root / sub
        if folder.is_dir():
            files = reader.find_inputs([folder])
            if files:
                out.append((f"recorded {name} {files[0].name}", next(iter(reader.read_file(files[0])))))
    return out


def _from_bundle(folder: Path, decode_overrides: list[str]):
    """(model, bundle config, source) of a bundle folder: its weights.npz in its model config, its model.json's
    configs with ``decode_overrides``, and the source it records (the checkpoint it came from), plus the bundle."""
    from densetnt_export.config import BundleConfig
    from densetnt_export.weights import model_from_bundle
    from densetnt_rt.model.manifest import MANIFEST, read_manifest

    manifest = read_manifest(folder / MANIFEST)
    source = {**(manifest.raw.get("source") or {}), "bundle": {"model_id": manifest.raw.get("model_id")}}
    return model_from_bundle(folder), BundleConfig.from_manifest(manifest, decode_overrides), source


@click.command("export")
@click.argument("checkpoint", type=click.Path(exists=True))
@click.option("-o", "--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Bundle folder to write.")
@click.option(
    "--scenes",
    "parity_scenes",
    multiple=True,
    type=click.Path(exists=True),
    help="Scene files/folders checked for onnxruntime-vs-torch parity besides the built-in ones.",
)
@click.option(
    "--max-scenes",
    default=16,
    show_default=True,
    type=click.IntRange(1),
    help="At most this many scene files from --scenes.",
)
@click.option("--k", type=click.IntRange(1), help="Modes per target written to the bundle [the checkpoint's, 6].")
@click.option("--goals-per-stage", type=click.IntRange(1), help="Goals kept by NMS at each stage [6].")
@click.option(
    "--set", "sets", multiple=True, metavar="KEY=VALUE", help="DecodeConfig override, e.g. nms_radius_m=[2,3,5]."
)
@click.option(
    "--exporter",
    type=click.Choice(["auto", "dynamo", "torchscript"]),
    default="auto",
    show_default=True,
    help="auto: dynamo, falling back to TorchScript when dynamo fails.",
)
@click.option("--opset", default=18, show_default=True, type=click.IntRange(18, 23), help="ONNX opset.")
@click.option(
    "--fused-attention/--no-fused-attention",
    default=True,
    show_default=True,
    help="Run the plain attentions as onnxruntime's MultiHeadAttention (its flash kernel on the CPU); off: "
    "standard ONNX operators only, for runtimes other than onnxruntime.",
)
@click.option("--force", is_flag=True, help="Replace an existing bundle at BUNDLE_DIR.")
@click.option("--threads", type=click.IntRange(1), help="torch CPU threads.")
@click.option(
    "--workers",
    type=click.IntRange(1),
    help="Processes exporting the graphs side by side [one per core, at most 4]; 1: all in this process.",
)
def command(
    checkpoint,
    out_dir,
    parity_scenes,
    max_scenes,
    k,
    goals_per_stage,
    sets,
    exporter,
    opset,
    fused_attention,
    force,
    threads,
    workers,
) -> None:
    """Export CHECKPOINT's encoder, goal scorer and completer to ONNX, check onnxruntime against torch, and write
    the bundle (three graphs + model.json) that `densetnt-rt predict --model` loads. CHECKPOINT may be a bundle
    folder instead (its weights and configs, exported again)."""
    import torch

    from densetnt.train.checkpoint import load_checkpoint, model_from_checkpoint
    from densetnt_export.bundle import export_bundle
    from densetnt_export.config import BundleConfig
    from densetnt_export.onnx_export import ExportError
    from densetnt_export.parity import ParityError
    from densetnt_rt.model.manifest import sha256_file

    if threads:
        torch.set_num_threads(threads)
    start = time.perf_counter()
    try:
        extra = [f"k={k}"] * (k is not None) + [f"goals_per_stage={goals_per_stage}"] * (goals_per_stage is not None)
        if Path(checkpoint).is_dir():
            model, bundle_cfg, source = _from_bundle(Path(checkpoint), extra + list(sets))
        else:
            doc = load_checkpoint(checkpoint)
            model, cfg = model_from_checkpoint(doc)
            bundle_cfg = BundleConfig.from_train_config(cfg, extra + list(sets))
            source = {
                "checkpoint": str(checkpoint),
                "sha256": sha256_file(Path(checkpoint)),
                "epoch": doc.get("epoch"),
                "step": doc.get("step"),
                "metrics": doc.get("metrics", {}),
            }
        scenes = _recorded_scenes() + _load_scenes(parity_scenes, max_scenes)
        res = export_bundle(
            model,
            bundle_cfg,
            out_dir,
            scenes=scenes,
            opset=opset,
            exporter=exporter,
            overwrite=force,
            fuse_attentions=fused_attention,
            source=source,
            workers=workers,
            log=click.echo,
        )
    except (DenseTNTError, ExportError, ParityError, FileExistsError, FileNotFoundError, ValueError) as e:
        raise click.ClickException(str(e)) from None
    m = res.manifest
    click.echo(
        f"{m['agent_type']} bundle {m['model_id']} ({m['precision']}) in {time.perf_counter() - start:.1f} s: "
        f"{res.path}"
    )
