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
from pathlib import Path

from common import (AV2_KEYS, ROOT, SYNTH_TEST_SEED, WAYMO_KEYS, WAYMO_STEPS, argoverse_row, real_scenes,
                    synth_test_scenes, table)
from densetnt_rt.baselines import BaselinePredictor
from densetnt_rt.predictor import Predictor
from densetnt_rt.progress import Progress
from densetnt_rt.scene import Scene

from densetnt.train.config import AGENT_TYPES
from densetnt.train.evaluation import evaluate_predictor


def waymo_rows(predictor, scenes: list[Scene]) -> dict[str, dict[str, float]]:
    """Every tracks_to_predict target of every type, pooled over targets."""
    return evaluate_predictor(predictor, scenes, AGENT_TYPES, WAYMO_STEPS, overall="samples")[0]


def synth_rows(predictor, agent: str, n: int) -> dict[str, float]:
    scenes = Progress(synth_test_scenes(agent, n), f"synthetic {agent}", total=n, unit="scenes")
    return evaluate_predictor(predictor, scenes, [agent], WAYMO_STEPS)[0].get(agent, {})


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
    for agent in AGENT_TYPES:
        result["synthetic"][agent] = {name: synth_rows(p, agent, args.synth_scenes) for name, p in predictors.items()}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "accuracy.json").write_text(json.dumps(result, indent=1, default=float))
    md = render(result, args)
    (args.out / "accuracy.md").write_text(md)
    print(md)
    print(f"done in {time.perf_counter() - start:.0f} s")


def render(result: dict, args) -> str:
    out = ["## Real recorded scenes", "", "Argoverse 2, focal tracks, 6 s (K = 6):", ""]
    out += table(result["argoverse2_6s"], AV2_KEYS)
    out += ["", "Waymo, tracks_to_predict of the 3 Waymo scenes (all types pooled):", ""]
    out += table({name: rows.get("all", {}) for name, rows in result["waymo"].items()}, WAYMO_KEYS)
    out += ["", f"## Synthetic test split ({args.synth_scenes} scenes per agent type, seeds from {SYNTH_TEST_SEED})", ""]
    for agent, by_pred in result["synthetic"].items():
        out += [f"{agent}:", "", *table(by_pred, WAYMO_KEYS), ""]
    return "\n".join(out)


if __name__ == "__main__":
    main()
