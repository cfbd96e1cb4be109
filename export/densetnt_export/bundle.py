"""``export_bundle``: a torch model + its configs -> a checked bundle folder (three graphs + model.json, and the
torch weights for comparisons, weights.npz).

Everything is written into a temporary sibling of the output folder, checked there (ONNX checker, onnxruntime vs
torch parity, the runtime's own manifest/sha256/signature checks), and only then renamed into place, so a crash
or a failed check never leaves a half-written bundle behind.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from densetnt.model import DenseTNT, TorchBackend
from densetnt_export.config import BundleConfig
from densetnt_export.fuse_attention import fuse_attention
from densetnt_export.manifest import build_manifest, graph_entry, identifiers, model_id, stamp, write_manifest
from densetnt_export.onnx_export import OPSET, ExportedGraph, export_graphs
from densetnt_export.parity import ParityReport, Tolerances, check_onnx, check_parity
from densetnt_export.probe_scenes import probe_scenes
from densetnt_export.signature import graph_signatures
from densetnt_export.weights import write_weights
from densetnt_export.wrappers import graph_modules
from densetnt_rt.atomic import atomic_write_bytes
from densetnt_rt.model.manifest import MANIFEST, read_manifest, sha256_file
from densetnt_rt.model.ort_backend import OrtBackend
from densetnt_rt.scene import Scene

PRECISION = "float32"  # what bundles hold (int8 does not pay: benchmarks/int8_static.py)


@dataclass(frozen=True)
class ExportResult:
    """path: the bundle folder; manifest: its model.json; parity: the graphs' report (enforced)."""

    path: Path
    manifest: dict
    parity: ParityReport


def export_bundle(
    model: DenseTNT,
    config: BundleConfig,
    out_dir: str | Path,
    *,
    scenes: Sequence[tuple[str, Scene]] = (),
    opset: int = OPSET,
    exporter: str = "auto",
    tolerances: Tolerances = Tolerances(),
    overwrite: bool = False,
    fuse_attentions: bool = True,
    source: dict | None = None,
    workers: int | None = None,
    log: Callable[[str], None] = lambda _: None,
) -> ExportResult:
    """Export ``model`` for ``config.agent_type`` into ``out_dir``.

    scenes: (name, scene) pairs checked for parity besides the synthetic batches and the built-in probe scenes;
    source: what the weights came from (recorded as is); fuse_attentions: run the graphs' plain attentions as
    onnxruntime's fused kernel (:mod:`densetnt_export.fuse_attention`; parity is checked on the fused graphs);
    workers: processes exporting the graphs side by side (:func:`~densetnt_export.onnx_export.export_graphs`).
    Raises ParityError when onnxruntime and torch differ beyond ``tolerances``, FileExistsError when ``out_dir``
    exists and not ``overwrite``.
    """
    out = Path(out_dir)
    if out.exists() and not (overwrite and out.is_dir()):
        raise FileExistsError(f"{out}: already exists (pass overwrite=True / --force to replace a bundle)")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    try:
        job = _Job(
            model,
            config,
            list(scenes) + [(s.scenario_id, s) for s in probe_scenes()],
            opset,
            tolerances,
            source,
            log,
            fuse_attentions,
            workers,
        )
        doc, parity = _build(job, tmp, exporter)
        _install(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    log(f"wrote {out}")
    return ExportResult(out, doc, parity)


@dataclass
class _Job:
    """Everything the build steps share."""

    model: DenseTNT
    config: BundleConfig
    scenes: list[tuple[str, Scene]]
    opset: int
    tolerances: Tolerances
    source: dict | None
    log: Callable[[str], None]
    fuse: bool = True
    workers: int | None = None
    mid: str = ""
    exported: dict[str, ExportedGraph] | None = None

    def manifest(self, graphs: dict[str, dict], **extra) -> dict:
        return build_manifest(
            self.model.config, self.config, self.mid, graphs, precision=PRECISION, source=self.source, **extra
        )

    def write_graphs(self, folder: Path) -> dict[str, dict]:
        """Fuse the attentions of each exported graph (unless ``fuse`` is off), stamp and write it as
        ``<name>.onnx``; returns the model.json ``graphs`` section."""
        sigs, entries = graph_signatures(self.model.config), {}
        for name, e in self.exported.items():
            proto, fused = fuse_attention(e.model) if self.fuse else (e.model, 0)
            self.log(f"{name}: {fused} attention(s) fused")
            file = f"{name}.onnx"
            stamped = stamp(proto, identifiers(name, self.config, self.mid, PRECISION))
            atomic_write_bytes(folder / file, stamped.SerializeToString())
            entries[name] = graph_entry(
                sigs[name], file, sha256_file(folder / file), self.opset, e.exporter, e.fallback_reason, fused
            )
        return entries

    def parity(self, folder: Path) -> ParityReport:
        """ONNX checker on the graphs of ``folder``, then onnxruntime (loaded by the runtime) against torch."""
        check_onnx(sorted(folder.glob("*.onnx")))
        mc = self.model.config
        ort = OrtBackend(read_manifest(folder / MANIFEST))
        return check_parity(
            TorchBackend(self.model),
            ort,
            graph_signatures(mc),
            self.config,
            mc.dt_s,
            mc.future_steps,
            self.scenes,
            self.tolerances,
            horizons_s=mc.horizons_s,
            goal_radius_m=mc.goal_radius_m,
            map_only=mc.map_context == "map",
        )


def _build(job: _Job, tmp: Path, exporter: str):
    """Export, write, check; returns (model.json document, parity report)."""
    start = time.perf_counter()
    job.mid, mods, sigs = model_id(job.model), graph_modules(job.model), graph_signatures(job.model.config)

    def done(e: ExportedGraph) -> None:
        job.log(f"exported {e.name} with the {e.exporter} exporter in {e.seconds:.1f} s")

    job.exported = export_graphs(mods, sigs, job.opset, exporter, job.workers, done)  # GRAPHS, then SHARED_GRAPHS
    timings = {f"export_{name}": e.seconds for name, e in job.exported.items()}
    timings["export_wall"] = time.perf_counter() - start
    graphs = job.write_graphs(tmp)
    write_manifest(tmp, job.manifest(graphs))
    t = time.perf_counter()
    parity = job.parity(tmp)
    timings["parity"] = time.perf_counter() - t
    job.log(f"parity: max |onnxruntime - torch| {_fmt(parity.max_abs_diff)} over {len(parity.cases)} cases")
    timings["total"] = time.perf_counter() - start
    weights = write_weights(job.model, tmp)
    doc = job.manifest(graphs, parity=parity.to_dict(), timings_s=timings, weights=weights)
    write_manifest(tmp, doc)
    OrtBackend(read_manifest(tmp / MANIFEST))  # the runtime's own checks, on the final files
    return doc, parity


def _install(tmp: Path, out: Path) -> None:
    """Rename the finished ``tmp`` folder to ``out``; an existing bundle there is swapped out, then removed.
    The folder and files get ordinary permissions (the temporary ones are private to the user)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)
    for f in tmp.iterdir():
        os.chmod(f, 0o666 & ~umask)
    if not out.exists():
        os.replace(tmp, out)
        return
    old = out.with_name(f".{out.name}.old-{os.getpid()}")
    os.replace(out, old)
    try:
        os.replace(tmp, out)
    except BaseException:
        os.replace(old, out)
        raise
    shutil.rmtree(old, ignore_errors=True)


def _fmt(diffs: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:.2g}" for k, v in sorted(diffs.items()))
