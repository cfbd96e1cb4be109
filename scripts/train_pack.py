"""Train, export and install the default model pack (one bundle per agent type) in one command.

    python scripts/train_pack.py [--scenes 1500] [--minutes-per-type 25,12,12] [--out runs/pack]

Steps, each with its own progress bar: generate synthetic train/validation scenes with the project's generator
(`densetnt synth`), train one model per agent type (`densetnt train`, CPU-scaled recipe below), export each
(`densetnt export`, with the onnxruntime-vs-torch parity check), then copy the bundles into
runtime/densetnt_rt/models/default/. Prints the total time at the end.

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
from pathlib import Path

from densetnt.train.recipes import recipe_args

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
PACK = ROOT / "runtime" / "densetnt_rt" / "models" / "default"
TYPES = ("vehicle", "pedestrian", "cyclist")


def run(cmd: list[str]) -> None:
    print("$", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=1500, help="synthetic training scenes (shared by the 3 types)")
    ap.add_argument("--val-scenes", type=int, default=80)
    ap.add_argument("--epochs", default="6,8,8", help="epochs per type (vehicle, pedestrian, cyclist)")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "pack")
    ap.add_argument("--data", type=Path, default=None, help="existing folder with train/ and val/ scenes")
    ap.add_argument("--no-install", action="store_true", help="do not copy the bundles into the runtime")
    args = ap.parse_args()
    start = time.perf_counter()
    exe = [sys.executable, "-m", "densetnt"]
    data = args.data or args.out / "data"
    if args.data is None:
        run(exe + ["synth", "-n", str(args.scenes), "--seed", "0", "-o", str(data / "train"), "--workers", "2"])
        run(exe + ["synth", "-n", str(args.val_scenes), "--seed", "100000", "-o", str(data / "val"), "--workers", "2"])
    parity = [str(data / "val")]
    if SHARED.is_dir():  # real recorded scenes also check onnxruntime against torch (never trained on)
        real = args.out / "real"
        run(exe + ["convert", "--from", "waymo", str(SHARED / "waymo"), "-o", str(real)])
        run(exe + ["convert", "--from", "av2", str(SHARED / "av2"), "-o", str(real)])
        parity.insert(0, str(real))
    epochs = dict(zip(TYPES, (int(e) for e in args.epochs.split(","))))
    bundles = []
    for agent in TYPES:
        run_dir = args.out / agent
        run(exe + ["train", "--agent-type", agent, "--train-dir", str(data / "train"), "--val-dir", str(data / "val"),
                   "--cache-dir", str(args.out / "cache"), "-o", str(run_dir), "--epochs", str(epochs[agent]),
                   *recipe_args()])
        bundle = args.out / "bundles" / agent
        run(exe + ["export", str(run_dir / "best.pt"), "-o", str(bundle), "--force", "--max-scenes", "6",
                   *[a for s in parity for a in ("--scenes", s)]])
        bundles.append(bundle)
    if not args.no_install:
        if PACK.exists():
            shutil.rmtree(PACK)
        for b in bundles:
            shutil.copytree(b, PACK / b.name)
        print(f"installed {len(bundles)} bundles into {PACK}")
    print(f"pack done in {(time.perf_counter() - start) / 60:.1f} min")


if __name__ == "__main__":
    main()
