"""What candidate architectures cost before any is trained: bundles with seeded random weights, exported from a
model config and timed through the runtime per stage, in one process.

    python benchmarks/pricing.py [--variant NAME:KEY=VALUE,...]... [--runs 8] [--out DIR] [--smoke]

Speed does not depend on the weights, except how many 8 s prefixes the best-first stage scores before the top K
are settled (random weights score nearly all of them), so compare the encoder and the 3 s and 5 s scorers, which
make a fixed number of calls. Each variant overrides keys of the shipped vehicle bundle's ``model`` section;
``encoder=scene`` also puts the polylines in their own frames (as ``recipes.SCENE_ENCODER``, with its 50 m / 25 m
radii unless given); ``goals.KEY=VALUE`` overrides the goal sampling (``goals.lattice=scene`` with
``goal_context=shared``: the scene's targets share each goal cell's context). Cases: the Waymo fixture (../shared/data) with 1 and 8 targets, else the synthetic 50-lane
scene. Reported: p50 over --runs timed runs (after 2 warm-ups, variants interleaved) end to end and per stage, for
several targets summed over the two threads. Writes pricing.json and pricing.md to --out.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "2")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from dataclasses import asdict, replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from common import ROOT, cpu_name  # noqa: E402
from latency_cases import make_cases  # noqa: E402

from densetnt.realdata import real_data_root  # noqa: E402
from densetnt_rt.model.manifest import MANIFEST  # noqa: E402
from densetnt_rt.model.pack import DEFAULT_PACK  # noqa: E402

PACK_MODEL = DEFAULT_PACK / "vehicle" / MANIFEST  # the shipped vehicle bundle: the variants' base
DEFAULT_VARIANTS = (
    "target-h64-d2:",
    "target-h64-d1:subgraph_depth=1",
    "target-h48-d2:hidden_size=48",
    "target-h48-d1:hidden_size=48,subgraph_depth=1",
    "target-h32-d2:hidden_size=32",
    "scene-h64-d2:encoder=scene",
    "scene-h64-d1:encoder=scene,subgraph_depth=1",
    "scene-h32-d2:encoder=scene,hidden_size=32",
    "shared-h64-d2:encoder=scene,goal_context=shared,goals.lattice=scene",
)
SMOKE_VARIANTS = ("target-h8:hidden_size=8,subgraph_depth=1", "scene-h8:encoder=scene,hidden_size=8,subgraph_depth=1")
SCENE_RADII = {"global_radius_m": 50.0, "goal_radius_m": 25.0}


def parse_variant(text: str) -> tuple[str, dict[str, str]]:
    """``NAME:KEY=VALUE,...`` -> (NAME, {KEY: VALUE}); one clear error for a malformed one."""
    name, sep, rest = text.partition(":")
    pairs = [p for p in rest.split(",") if p]
    if not sep or not name or any("=" not in p for p in pairs):
        sys.exit(f"pricing.py: --variant {text!r}: expected NAME:KEY=VALUE,...")
    return name, dict(p.split("=", 1) for p in pairs)


def model_section(base: dict, overrides: dict[str, str]) -> dict:
    """The pack's model section with ``overrides`` (parsed and typed as `densetnt train --set` does); scene radii
    added for ``encoder=scene``."""
    from densetnt.model import ModelConfig

    raw = {**ModelConfig().to_dict(), **base}
    if overrides.get("encoder") == "scene":
        raw.update(SCENE_RADII)
    model = {k: v for k, v in overrides.items() if not k.startswith("goals.")}
    return _typed(ModelConfig, raw, model, "model", "densetnt.model.ModelConfig").to_dict()


def goals_section(base, overrides: dict[str, str]):
    """The pack's GoalConfig with the ``goals.KEY`` overrides."""
    from densetnt_rt.goals import GoalConfig

    goals = {k.removeprefix("goals."): v for k, v in overrides.items() if k.startswith("goals.")}
    return _typed(GoalConfig, asdict(base), goals, "goals", "densetnt_rt.goals.GoalConfig")


def _typed(cls: type, base: dict, overrides: dict[str, str], section: str, where: str):
    """``cls`` built from ``base`` with ``overrides`` applied by ``densetnt.train.config.apply_overrides``."""
    from densetnt.train.config import apply_overrides
    from densetnt.train.typed import build

    for key in overrides:
        if key not in base:
            sys.exit(f"pricing.py: unknown {section} key {key!r} ({where})")
    return build(cls, apply_overrides(base, [f"{k}={v}" for k, v in overrides.items()]), section)


def export_variant(name: str, overrides: dict[str, str], out_dir: Path, seed: int) -> Path:
    """A bundle of ``name`` with seeded random weights in ``out_dir / name``."""
    import torch

    from densetnt.model import DenseTNT, ModelConfig
    from densetnt_export.bundle import export_bundle
    from densetnt_export.config import BundleConfig
    from densetnt_rt.model.manifest import read_manifest

    manifest = read_manifest(PACK_MODEL)
    raw = model_section(manifest.raw["model"], overrides)
    vectoriser = manifest.vectoriser
    if raw["encoder"] == "scene":
        vectoriser = replace(vectoriser, frame="polyline")
    torch.manual_seed(seed)
    model = DenseTNT(ModelConfig.from_dict(raw)).eval()
    config = BundleConfig(manifest.agent_type, vectoriser, goals_section(manifest.goals, overrides), manifest.decode)
    return export_bundle(model, config, out_dir / name, overwrite=True).path


def time_variants(predictors: dict, cases, runs: int) -> dict[str, dict[str, dict[str, float]]]:
    """{case: {variant: {"end to end": p50 ms, stage: p50 ms}}}, variants interleaved run by run."""
    from densetnt_rt.timing import NO_TIMER, StageTimer

    out: dict[str, dict[str, dict[str, float]]] = {}
    for case in cases:
        samples: dict[str, dict[str, list[float]]] = {n: {} for n in predictors}
        for p in predictors.values():
            for _ in range(2):
                p.predict(case.scene)
        for _ in range(runs):
            for name, p in predictors.items():
                timer = StageTimer()
                p.timer = timer
                t0 = time.perf_counter()
                p.predict(case.scene)
                samples[name].setdefault("end to end", []).append((time.perf_counter() - t0) * 1e3)
                p.timer = NO_TIMER
                for stage, seconds in timer.seconds.items():
                    samples[name].setdefault(stage, []).append(seconds * 1e3)
        out[case.name] = {n: {k: float(np.median(v)) for k, v in s.items()} for n, s in samples.items()}
        print(f"{case.name}: " + ", ".join(f"{n} {r['end to end']:.1f} ms" for n, r in out[case.name].items()))
    return out


def render(results: dict, variants: dict[str, dict[str, str]], runs: int) -> str:
    stages = ["end to end", "vectorise", "goal sampling", "encoder", "scorer 3s", "scorer 5s", "scorer 8s"]
    stages += ["nms + ranking", "completer"]
    lines = [
        "# Architecture pricing (random weights)",
        "",
        f"{time.strftime('%Y-%m-%d')}, {cpu_name()}, 2 cores, `python benchmarks/pricing.py` ({runs} runs per "
        "variant, interleaved; p50 ms; several targets summed over the two threads). Speed, not accuracy: the "
        "8 s scorer depends on the weights (random ones score nearly every prefix).",
        "",
        "| variant | overrides |",
        "|---|---|",
        *[f"| {n} | {', '.join(f'{k}={v}' for k, v in o.items()) or '(the pack)'} |" for n, o in variants.items()],
    ]
    for case, rows in results.items():
        lines += ["", f"## {case}", "", "| variant | " + " | ".join(stages) + " |", "|---|" + "---|" * len(stages)]
        for name, r in rows.items():
            lines.append(f"| {name} | " + " | ".join(f"{r.get(s, 0.0):.1f}" for s in stages) + " |")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--variant", action="append", default=[], help="NAME:KEY=VALUE,... (repeatable)")
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "pricing")
    ap.add_argument("--smoke", action="store_true", help="two tiny variants, one synthetic case, 2 runs")
    a = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, sorted(os.sched_getaffinity(0))[:2])
    variants = dict(parse_variant(v) for v in (a.variant or (SMOKE_VARIANTS if a.smoke else DEFAULT_VARIANTS)))
    runs = 2 if a.smoke else a.runs
    from densetnt_rt.predictor import Predictor

    with tempfile.TemporaryDirectory() as tmp:
        predictors = {}
        for name, overrides in variants.items():
            predictors[name] = Predictor.load(export_variant(name, overrides, Path(tmp), a.seed), threads=2)
            print(f"exported {name}", flush=True)
        cases = make_cases(None if a.smoke else real_data_root(), smoke=a.smoke)
        first = "waymo" if cases[0].name.startswith("waymo") else "synthetic 50 lanes"
        cases = [c for c in cases if c.name.startswith(first)]
        results = time_variants(predictors, cases, runs)
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "pricing.json").write_text(json.dumps({"variants": variants, "results": results}, indent=1) + "\n")
    (a.out / "pricing.md").write_text(render(results, variants, runs))
    print(f"wrote {a.out / 'pricing.md'}")


if __name__ == "__main__":
    main()
