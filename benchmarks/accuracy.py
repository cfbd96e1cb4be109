"""Accuracy of a model pack against kinematic baselines, on the real recorded scenes in ../shared/data and on a
seeded synthetic test split, all scored by the runtime's metrics.

    python benchmarks/accuracy.py [--model PACK] [--sparse PACK] [--synth-scenes 1000] [--out DIR]

Real scenes: the Argoverse 2 scenes (focal tracks, 6 s: minADE, minFDE, miss rate at 2 m, brier-minFDE, K = 6)
and the Waymo scenes (tracks_to_predict at 3/5/8 s: minADE, minFDE, miss rate, mAP). Baselines: constant velocity
and a K = 6 fan of constant speed/yaw-rate rollouts. Synthetic test split: scenes from seed 200000 on (never
used for training, which uses seeds below 100000, nor for validation, 100000-199999), per agent type.
Writes accuracy.json and accuracy.md to --out and prints the tables.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from densetnt_rt.baselines import BaselinePredictor
from densetnt_rt.metrics import MetricAccumulator, argoverse_metrics
from densetnt_rt.predictor import Predictor
from densetnt_rt.progress import Progress
from densetnt_rt.scene import Scene

from densetnt.train.evaluation import add_scene

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
AV2_STEPS = 60
WAYMO_STEPS = 80
SYNTH_TEST_SEED = 200000


def real_scenes() -> tuple[list[Scene], list[Scene]]:
    """(argoverse scenes, waymo scenes) converted with the project's readers."""
    if not SHARED.is_dir():
        return [], []
    from densetnt.readers import av2, waymo

    a = [s for f in av2.find_inputs([SHARED / "av2", SHARED / "av2_sensor"]) for s in av2.read_file(f)]
    w = [s for f in waymo.find_inputs([SHARED / "waymo"]) for s in waymo.read_file(f)]
    return a, w


def argoverse_row(predictor, scenes: list[Scene]) -> dict[str, float]:
    """Mean Argoverse 2 metrics over the focal tracks (targets[0]) at 6 s."""
    rows = []
    for scene in scenes:
        focal = replace(scene, targets=scene.targets[:1])
        (pred,) = predictor.predict(focal)
        c = scene.current_index
        gt = scene.track(focal.targets[0]).states[c + 1 : c + 1 + AV2_STEPS, :2]
        r = argoverse_metrics(pred.trajectories[:, :AV2_STEPS], pred.probabilities, gt, k=6)
        rows.append([r.min_ade, r.min_fde, r.miss, r.brier_min_fde])
    m = np.mean(rows, axis=0)
    return {"minADE": m[0], "minFDE": m[1], "MR@2m": m[2], "brier-minFDE": m[3], "n": len(rows)}


def waymo_rows(predictor, scenes: list[Scene]) -> dict[str, dict[str, float]]:
    acc = MetricAccumulator()
    for scene in scenes:
        for agent in ("vehicle", "pedestrian", "cyclist"):
            add_scene(acc, predictor, scene, agent, WAYMO_STEPS, scene.dt_s)
    return acc.compute(overall="samples")


def synth_rows(predictor, agent: str, n: int) -> dict[str, float]:
    from densetnt.synth import generate_scene

    acc = MetricAccumulator()
    for i in Progress(range(n), f"synthetic {agent}", unit="scenes"):
        add_scene(acc, predictor, generate_scene(SYNTH_TEST_SEED + i, target_type=agent), agent, WAYMO_STEPS, 0.1)
    return acc.compute().get(agent, {})


def fmt(v) -> str:
    return f"{v:.3f}" if isinstance(v, float) else str(v)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=None, help="pack or bundle (default: the pack installed in the runtime)")
    ap.add_argument("--sparse", default=None, help="a sparse-goal (TNT) pack to compare on the synthetic split")
    ap.add_argument("--synth-scenes", type=int, default=1000)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "accuracy")
    args = ap.parse_args()
    start = time.perf_counter()
    predictors = {"DenseTNT pack": Predictor.load(args.model), "constant velocity": BaselinePredictor("constant_velocity"),
                  "CV fan (K=6)": BaselinePredictor("cv_fan")}
    if args.sparse:
        predictors["sparse TNT"] = Predictor.load(args.sparse)
    av2_scenes, waymo_scenes = real_scenes()
    result: dict = {"argoverse2_6s": {}, "waymo": {}, "synthetic": {}}
    for name, p in predictors.items():
        if name == "sparse TNT":
            continue
        if av2_scenes:
            result["argoverse2_6s"][name] = argoverse_row(p, av2_scenes)
        if waymo_scenes:
            result["waymo"][name] = waymo_rows(p, waymo_scenes)
    for agent in ("vehicle", "pedestrian", "cyclist"):
        result["synthetic"][agent] = {name: synth_rows(p, agent, args.synth_scenes) for name, p in predictors.items()}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "accuracy.json").write_text(json.dumps(result, indent=1, default=float))
    md = render(result, args)
    (args.out / "accuracy.md").write_text(md)
    print(md)
    print(f"done in {time.perf_counter() - start:.0f} s")


def render(result: dict, args) -> str:
    out = ["## Real recorded scenes", "", "Argoverse 2, focal tracks, 6 s (K = 6):", "",
           "| predictor | minADE | minFDE | MR@2m | brier-minFDE | n |", "|---|---|---|---|---|---|"]
    for name, r in result["argoverse2_6s"].items():
        out.append(f"| {name} | " + " | ".join(fmt(r[k]) for k in ("minADE", "minFDE", "MR@2m", "brier-minFDE", "n")) + " |")
    keys = ["minADE@3s", "minFDE@3s", "MR@3s", "minADE@5s", "minFDE@5s", "MR@5s", "minADE@8s", "minFDE@8s", "MR@8s", "mAP"]
    out += ["", "Waymo, tracks_to_predict of the 3 Waymo scenes (all types pooled):", "",
            "| predictor | " + " | ".join(keys) + " |", "|---|" + "---|" * len(keys)]
    for name, rows in result["waymo"].items():
        r = rows.get("all", {})
        out.append(f"| {name} | " + " | ".join(fmt(float(r.get(k, float("nan")))) for k in keys) + " |")
    out += ["", f"## Synthetic test split ({args.synth_scenes} scenes per agent type, seeds from {SYNTH_TEST_SEED})", ""]
    for agent, by_pred in result["synthetic"].items():
        out += [f"{agent}:", "", "| predictor | " + " | ".join(keys) + " |", "|---|" + "---|" * len(keys)]
        for name, r in by_pred.items():
            out.append(f"| {name} | " + " | ".join(fmt(float(r.get(k, float("nan")))) for k in keys) + " |")
        out.append("")
    return "\n".join(out)


if __name__ == "__main__":
    main()
