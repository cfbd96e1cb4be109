"""Learning benchmark: DenseTNT (dense goals) against the sparse-goal TNT baseline and constant velocity, the
two models trained with the same CPU recipe, data and budget, all decoded by the runtime pipeline.

    python benchmarks/learning.py [--agent-type vehicle] [--train-scenes 1200] [--epochs 3] [--test-scenes 1000]
                                  [--targets-per-scene 1] [--out benchmarks/results/learning]

Steps: synthetic train (seeds 0..) and validation (seeds 100000..) scenes with `densetnt synth`; `densetnt train`
twice with the recipe of densetnt/train/recipes.py, once with dense goals and once with data.goals.mode=sparse
(lane anchors every 3 m); both best checkpoints then decode, with the torch backend, the seeded synthetic test
split (seeds from 200000, never trained or validated on; the first --targets-per-scene targets of the type in
each scene) and the real Waymo scenes of ../shared/data (every target of the type). Constant velocity and a
K = 6 fan of constant speed/yaw-rate rollouts are scored on the same targets. Writes learning.json and
learning.md to --out and prints the tables. A finished training run is reused (delete its folder to retrain).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

from common import ROOT, WAYMO_KEYS, WAYMO_STEPS, synth_test_scenes, table

from densetnt.realdata import read_real_set, real_data_location
from densetnt.synth.config import TEST_SEED, TRAIN_SEED, VAL_SEED
from densetnt.train.evaluation import torch_predictor
from densetnt.train.recipes import recipe_args
from densetnt.train.samples import training_targets
from densetnt_rt.baselines import BaselinePredictor
from densetnt_rt.evaluation import evaluate_predictor
from densetnt_rt.pipeline import DecodeConfig
from densetnt_rt.predictor import Predictor
from densetnt_rt.progress import Progress
from densetnt_rt.scene import Scene

VARIANTS = {"DenseTNT (dense goals)": [], "TNT (sparse lane goals)": ["data.goals.mode=sparse"]}
RUN_NAMES = {"DenseTNT (dense goals)": "dense", "TNT (sparse lane goals)": "sparse"}


def run(cmd: list[str]) -> None:
    print("$", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)


def make_data(out: Path, train_scenes: int, val_scenes: int) -> Path:
    exe = [sys.executable, "-m", "densetnt", "synth", "--workers", "2"]
    data = out / "data"
    for name, n, seed in (("train", train_scenes, TRAIN_SEED), ("val", val_scenes, VAL_SEED)):
        if len(list((data / name).glob("*.json.gz"))) != n:
            run(exe + ["-n", str(n), "--seed", str(seed), "-o", str(data / name)])
    return data


def train(out: Path, data: Path, agent: str, epochs: int, extra: list[str], name: str) -> Path:
    run_dir = out / "runs" / name
    log = run_dir / "log.jsonl"
    done = log.is_file() and sum('"event": "epoch"' in line for line in log.read_text().splitlines()) >= epochs
    if not done:
        run(
            [
                sys.executable,
                "-m",
                "densetnt",
                "train",
                "--agent-type",
                agent,
                "--train-dir",
                str(data / "train"),
                "--val-dir",
                str(data / "val"),
                "--cache-dir",
                str(out / "cache" / name),
                "-o",
                str(run_dir),
                "--epochs",
                str(epochs),
                *recipe_args(extra),
            ]
        )
    return run_dir / "best.pt"


def focal(scenes: list[Scene], agent: str, per_scene: int) -> list[Scene]:
    """Each scene restricted to its first ``per_scene`` targets of ``agent`` (scenes without one are left out)."""
    out = []
    for s in scenes:
        tids = training_targets(s, agent)[:per_scene]
        if tids:
            out.append(replace(s, targets=tuple(tids)))
    return out


def evaluate(predictors: dict, scenes: list[Scene], agent: str, label: str) -> dict[str, dict]:
    rows = {}
    for name, p in predictors.items():
        steps = None if isinstance(p, Predictor) else WAYMO_STEPS
        table_, counts = evaluate_predictor(p, Progress(scenes, f"{label}: {name}", unit="scenes"), [agent], steps)
        rows[name] = {**table_.get(agent, {}), "targets": counts[agent]}
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agent-type", default="vehicle", choices=["vehicle", "pedestrian", "cyclist"])
    ap.add_argument("--train-scenes", type=int, default=1200)
    ap.add_argument("--val-scenes", type=int, default=64)
    ap.add_argument("--epochs", type=int, default=3)
    ap.add_argument("--test-scenes", type=int, default=1000)
    ap.add_argument("--targets-per-scene", type=int, default=1)
    ap.add_argument("--work", type=Path, default=ROOT / "runs" / "learning", help="data, caches and runs")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "learning")
    args = ap.parse_args()
    start = time.perf_counter()
    import torch

    from densetnt.train.checkpoint import model_from_checkpoint
    from densetnt.train.typed import build

    torch.set_num_threads(2)
    data = make_data(args.work, args.train_scenes, args.val_scenes)
    train_s = {}
    predictors = {}
    for name, extra in VARIANTS.items():
        t0 = time.perf_counter()
        ckpt = train(args.work, data, args.agent_type, args.epochs, extra, RUN_NAMES[name])
        train_s[name] = time.perf_counter() - t0
        model, cfg = model_from_checkpoint(ckpt)
        predictors[name] = torch_predictor(model, cfg.data, build(DecodeConfig, cfg.decode, "decode"))
    predictors["constant velocity"] = BaselinePredictor("constant_velocity")
    predictors["CV fan (K=6)"] = BaselinePredictor("cv_fan")
    test = list(
        Progress(
            synth_test_scenes(args.agent_type, args.test_scenes),
            "synthetic test split",
            total=args.test_scenes,
            unit="scenes",
        )
    )
    result = {
        "args": {k: str(v) for k, v in vars(args).items()},
        "train_seconds": train_s,
        "synthetic": evaluate(
            predictors, focal(test, args.agent_type, args.targets_per_scene), args.agent_type, "synthetic"
        ),
    }
    waymo = read_real_set("waymo")
    if waymo:
        result["waymo"] = evaluate(predictors, waymo, args.agent_type, "waymo")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "learning.json").write_text(json.dumps(result, indent=1, default=float) + "\n")
    md = render(result, args)
    (args.out / "learning.md").write_text(md + "\n")
    print(md)
    print(f"done in {(time.perf_counter() - start) / 60:.1f} min")


def render(result: dict, args) -> str:
    keys = (*WAYMO_KEYS, "targets")
    out = [
        f"Synthetic test split: {args.test_scenes} scenes (seeds from {TEST_SEED}), {args.agent_type}, "
        f"first {args.targets_per_scene} target(s) per scene; models trained {args.epochs} epochs on "
        f"{args.train_scenes} scenes:",
        "",
        *table(result["synthetic"], keys),
    ]
    if "waymo" in result:
        out += [
            "",
            f"Real Waymo scenes in {real_data_location()}, every {args.agent_type} target:",
            "",
            *table(result["waymo"], keys),
        ]
    out += ["", "Training time: " + ", ".join(f"{k} {v / 60:.1f} min" for k, v in result["train_seconds"].items())]
    return "\n".join(out)


if __name__ == "__main__":
    main()
