"""Train, export and install the default model pack (one bundle per agent type) in one command.

    python scripts/train_pack.py [--scenes 3000,1500,1500] [--epochs 3,3,3] [--out runs/pack] [--goals sparse]
                                 [--init-from PACK] [--real-repeat 4] [--encoder target|scene|shared]

Steps, each with its own progress bar: generate synthetic train/validation scenes with the project's generator
(`densetnt synth --target-type T`: every scene of type T's set holds a target of that type, so the rarer
cyclists get as many scenes as the others), train one model per agent type (`densetnt train`, CPU-scaled recipe
below), export each (`densetnt export`, with the onnxruntime-vs-torch parity check), then copy the bundles into
runtime/densetnt_rt/models/default/. Prints the total time at the end. ``--goals sparse`` trains the sparse TNT
baseline pack (lane anchors) with the same data and recipe and does not install it (benchmarks/accuracy.py
--sparse compares the two).

Seeds: training scenes from 0, validation from 100000; the benchmarks' test split starts at 200000.

Real scenes (densetnt.realdata): when present, the tune half of waymo_gd (every moving track a target) joins each
type's training set, ``--real-repeat`` times (oversampled: it is ~200 vehicle targets against ~12,000
synthetic ones); the report half, the Waymo fixtures and Argoverse 2 are never trained on. ``--init-from PACK``
starts each type from that pack's bundle weights (weights.npz) instead of random weights.

The CPU-scaled recipe (densetnt/train/recipes.py, shared with benchmarks/learning.py) keeps the paper's
optimiser and shrinks the model and the candidates scored per training target so that a pack trains in well
under 3 hours on 2 cores.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

from densetnt.realdata import TUNE_SET, read_real_set, real_data_root, with_moving_targets
from densetnt.synth.config import TRAIN_SEED, VAL_SEED
from densetnt.train.recipes import SCENE_ENCODER, SHARED_GOAL_CONTEXT, recipe_args
from densetnt_rt.scene.io import save_scene
from densetnt_rt.scene.model import PREDICTED_TYPES

ROOT = Path(__file__).resolve().parents[1]
PACK = ROOT / "runtime" / "densetnt_rt" / "models" / "default"
TYPES = PREDICTED_TYPES


def run(cmd: list[str]) -> None:
    print("$", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)


def per_type(value: str) -> dict[str, int]:
    """ "2500,1500,1500" -> {"vehicle": 2500, "pedestrian": 1500, "cyclist": 1500} (one number: every type)."""
    parts = [int(v) for v in value.split(",")]
    if len(parts) == 1:
        parts *= len(TYPES)
    if len(parts) != len(TYPES) or min(parts) < 1:
        raise SystemExit(f"expected 1 or {len(TYPES)} positive integers (vehicle,pedestrian,cyclist), got {value!r}")
    return dict(zip(TYPES, parts))


def write_real_tune(data: Path, repeat: int) -> None:
    """The real tune half (every moving track a target) as scene files in ``data/TYPE/train/real/``, ``repeat``
    copies each (the copies differ only in their file name and scenario id)."""
    scenes = [with_moving_targets(s, future_steps=80) for s in read_real_set(TUNE_SET)]
    for agent in TYPES:
        folder = data / agent / "train" / "real"
        folder.mkdir(parents=True, exist_ok=True)
        for scene in scenes:
            if not any(scene.track(t).type == agent for t in scene.targets):
                continue
            for r in range(repeat):
                name = f"{scene.scenario_id}-r{r}"
                save_scene(replace(scene, scenario_id=name), folder / f"{name}.json.gz")
    print(f"real tune half: {len(scenes)} scenes x {repeat} into {data}/TYPE/train/real", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--scenes", default="3000,1500,1500", help="synthetic training scenes per type (vehicle, pedestrian, cyclist)"
    )
    ap.add_argument("--val-scenes", type=int, default=80, help="validation scenes per type")
    ap.add_argument("--epochs", default="3,3,3", help="epochs per type (vehicle, pedestrian, cyclist)")
    ap.add_argument("--lr-step-epochs", type=int, default=2, help="learning rate x 0.3 every this many epochs")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "pack")
    ap.add_argument("--data", type=Path, default=None, help="existing folder with TYPE/train/ and TYPE/val/ scenes")
    ap.add_argument("--no-install", action="store_true", help="do not copy the bundles into the runtime")
    ap.add_argument(
        "--goals", choices=("dense", "sparse"), default="dense", help="sparse: the TNT baseline pack (never installed)"
    )
    ap.add_argument("--init-from", type=Path, default=None, help="pack whose bundle weights start each type")
    ap.add_argument(
        "--types",
        default=",".join(TYPES),
        help="agent types to train (comma-separated); the others' bundles are copied unchanged from --init-from",
    )
    ap.add_argument(
        "--real-repeat",
        type=int,
        default=4,
        help="copies of the real tune half in each training set (0: synthetic only)",
    )
    ap.add_argument(
        "--encoder",
        choices=("target", "scene", "shared"),
        default="target",
        help="target: the paper's target-frame encoder; scene: one encoder pass per scene; shared: the scene encoder "
        "with the goal context shared by a scene's targets (densetnt/train/recipes.py)",
    )
    args = ap.parse_args()
    train_types = tuple(t for t in TYPES if t in args.types.split(","))
    if set(args.types.split(",")) - set(TYPES) or not train_types:
        raise SystemExit(f"--types: expected some of {','.join(TYPES)}, got {args.types!r}")
    if len(train_types) < len(TYPES) and args.init_from is None:
        raise SystemExit("--types without every type needs --init-from (the pack the other bundles come from)")
    sets = [f"optim.lr_step_epochs={args.lr_step_epochs}", f"data.goals.mode={args.goals}"]
    sets += {"target": [], "scene": list(SCENE_ENCODER), "shared": list(SHARED_GOAL_CONTEXT)}[args.encoder]
    start = time.perf_counter()
    exe = [sys.executable, "-m", "densetnt"]
    data = args.data or args.out / "data"
    scenes = per_type(args.scenes)
    epochs = per_type(args.epochs)
    if args.data is None:
        for agent in train_types:
            synth = exe + ["synth", "--target-type", agent, "--workers", "2"]
            run(synth + ["-n", str(scenes[agent]), "--seed", str(TRAIN_SEED), "-o", str(data / agent / "train")])
            run(synth + ["-n", str(args.val_scenes), "--seed", str(VAL_SEED), "-o", str(data / agent / "val")])
    parity = [str(data / train_types[0] / "val")]
    shared = real_data_root()
    if shared is not None:  # real recorded scenes also check onnxruntime against torch (never trained on)
        real = args.out / "real"
        run(exe + ["convert", "--from", "waymo", str(shared / "waymo"), "-o", str(real)])
        run(exe + ["convert", "--from", "av2", str(shared / "av2"), "-o", str(real)])
        parity.insert(0, str(real))
        if args.real_repeat > 0:
            write_real_tune(data, args.real_repeat)
    bundles = []
    for agent in TYPES:
        if agent not in train_types:
            kept = args.out / "bundles" / agent
            if kept.exists():
                shutil.rmtree(kept)
            shutil.copytree(args.init_from / agent, kept)
            print(f"{agent}: bundle kept from {args.init_from}", flush=True)
            bundles.append(kept)
            continue
        run_dir = args.out / agent
        init = ["--set", f"init_weights={args.init_from / agent / 'weights.npz'}"] if args.init_from else []
        run(
            exe
            + [
                "train",
                "--agent-type",
                agent,
                "--train-dir",
                str(data / agent / "train"),
                "--val-dir",
                str(data / agent / "val"),
                "--cache-dir",
                str(args.out / "cache"),
                "-o",
                str(run_dir),
                "--epochs",
                str(epochs[agent]),
                *recipe_args(sets),
                *init,
            ]
        )
        bundle = args.out / "bundles" / agent
        run(
            exe
            + [
                "export",
                str(run_dir / "best.pt"),
                "-o",
                str(bundle),
                "--force",
                "--max-scenes",
                "6",
                *[a for s in parity for a in ("--scenes", s)],
            ]
        )
        bundles.append(bundle)
    if not args.no_install and args.goals == "dense":
        if PACK.exists():
            shutil.rmtree(PACK)
        for b in bundles:
            shutil.copytree(b, PACK / b.name)
        print(f"installed {len(bundles)} bundles into {PACK}")
        run([sys.executable, str(ROOT / "scripts" / "pack_snapshot.py")])  # what the pack test compares with
    print(f"pack done in {(time.perf_counter() - start) / 60:.1f} min")


if __name__ == "__main__":
    main()
