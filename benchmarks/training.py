"""Training throughput on this machine and the projected time of the paper's recipe on 8 GPUs.

    python benchmarks/training.py [--scenes 2000] [--epochs 1] [--seeds 2] [--out benchmarks/results/training]

1. Data: ``--scenes`` synthetic training scenes and ``--val-scenes`` validation scenes written as Waymo Scenario
   TFRecords (``densetnt synth --format waymo``, seeds TRAIN_SEED / VAL_SEED), unless ``--data`` holds them.
2. The loader alone: samples/s of one StreamingDataset shard on one core (read, parse, vectorise, goals).
3. The same recipe (the shipped pack's CPU recipe, densetnt/train/recipes.py, on vehicle targets streamed from
   the TFRecords, validation on the validation TFRecords) trained
   ``--epochs`` epochs by ``torchrun --nproc_per_node 1`` (2 threads) and ``--nproc_per_node 2`` (1 thread each),
   each rank with one DataLoader worker, for seeds 0 .. ``--seeds``-1 (the spread between seeds of one kind is
   the noise the 1-rank / 2-rank difference is judged against). Per run: samples/s (all ranks and per process), the
   data loader's share of step time (time a rank waits for its next batch, from the run's log), the resident
   memory of the whole process tree sampled every second, and the validation metrics of the last epoch.
4. Projection: the paper's recipe (16 epochs over the Waymo training split, ``--waymo-samples`` vehicle
   targets) on 8 GPUs = 16 x samples / (8 x per-GPU samples/s). No GPU here, so the per-GPU rate is an
   assumption stated in the result: the measured FLOPs of a training sample (torch's FlopCounterMode, forward
   and backward) at ``--gpu-tflops`` achieved TFLOP/s, capped by the loader rate measured in 2. times
   ``--loader-cores`` CPU cores per GPU. With ``--gpu-samples-per-s`` (measured on a GPU) that rate is used.

Writes training.md, training.json and rss.png into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import ROOT, cpu_name

from densetnt.train.recipes import recipe_args

PAPER_EPOCHS, PAPER_GPUS = 16, 8
VAL_KEYS = ("val_loss", "val_minADE", "val_minFDE", "val_MR", "val_mAP", "val_tf_fde_m")


def rss_tree_mb(pid: int) -> float:
    """Resident memory (MB) of ``pid`` and all its descendants, from /proc."""
    total, todo, seen = 0, [pid], set()
    while todo:
        p = todo.pop()
        if p in seen:
            continue
        seen.add(p)
        try:
            for line in Path(f"/proc/{p}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1])
            for task in Path(f"/proc/{p}/task").iterdir():
                todo += [int(c) for c in (task / "children").read_text().split()]
        except (FileNotFoundError, ProcessLookupError, PermissionError):
            continue
    return total / 1024


def make_data(out: Path, scenes: int, val_scenes: int) -> tuple[Path, Path]:
    from densetnt.synth.config import TRAIN_SEED, VAL_SEED

    for name, n, seed in (("train", scenes, TRAIN_SEED), ("val", val_scenes, VAL_SEED)):
        d = out / name
        if not any(d.glob("*.tfrecord*")):
            per_file = min(25, max(1, n // 8))  # 25 scenes per file, at least 8 files (a shard per rank x worker)
            cmd = [sys.executable, "-m", "densetnt", "synth", "--format", "waymo", "-n", str(n), "--seed", str(seed)]
            cmd += ["--scenes-per-file", str(per_file), "-o", str(d), "--workers", "2"]
            subprocess.run(cmd, check=True)
    return out / "train", out / "val"


def loader_rate(train_dir: Path, max_scenes: int) -> dict[str, float]:
    """Samples/s and scenes/s of one streaming shard on one core (no training)."""
    import torch

    from densetnt.train.config import load_config
    from densetnt.train.streaming import StreamingDataset
    from densetnt_rt.readers.inputs import find_inputs_under

    torch.set_num_threads(1)
    cfg = load_config(ROOT / "densetnt/configs/vehicle.yaml")
    inputs = find_inputs_under(train_dir)
    ds = StreamingDataset(inputs, cfg.data, cfg.model, seed=0, buffer_scenes=8)
    start, n, scenes = time.perf_counter(), 0, set()
    for s in ds:
        n += 1
        scenes.add(s.scene_id)
        if len(scenes) > max_scenes:
            break
    dt = time.perf_counter() - start
    return {"samples_per_s": n / dt, "scenes_per_s": len(scenes) / dt, "samples": n, "scenes": len(scenes)}


def flops_per_sample(train_dir: Path) -> float:
    """Forward + backward FLOPs of one training sample of the paper's recipe (hidden 128, every candidate; mean
    over a batch of 16 samples)."""
    from torch.utils.flop_counter import FlopCounterMode

    from densetnt.model.densetnt import DenseTNT
    from densetnt.train.config import load_config
    from densetnt.train.data import collate
    from densetnt.train.losses import densetnt_loss
    from densetnt.train.streaming import StreamingDataset
    from densetnt_rt.readers.inputs import find_inputs_under

    cfg = load_config(ROOT / "densetnt/configs/vehicle.yaml")
    ds = StreamingDataset(find_inputs_under(train_dir), cfg.data, cfg.model, seed=0, buffer_scenes=8)
    samples = []
    for s in ds:
        samples.append(s)
        if len(samples) == 16:
            break
    batch = collate(samples)
    model = DenseTNT(cfg.model)
    with FlopCounterMode(display=False) as fc:
        lp, traj = model(*batch.model_inputs())
        densetnt_loss(lp, traj, batch, cfg.loss).total.backward()
    return fc.get_total_flops() / len(samples)


def train_run(name: str, nproc: int, seed: int, args, train_dir: Path, val_dir: Path, work: Path) -> dict:
    out = work / name
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={nproc}"]
    cmd += ["-m", "densetnt", "train", "--agent-type", "vehicle", "--train-dir", str(train_dir)]
    cmd += ["--val-dir", str(val_dir), "-o", str(out), "--epochs", str(args.epochs), "--seed", str(seed)]
    cmd += recipe_args(["data.num_workers=1", "log_every_steps=5", f"max_val_scenes={args.val_decode_scenes}"])
    cmd += ["--precision", args.precision]
    env = {**os.environ, "OMP_NUM_THREADS": str(2 // nproc), "PYTHONUNBUFFERED": "1"}
    print(f"[{name}] {' '.join(cmd[2:])}", file=sys.stderr)
    start = time.perf_counter()
    with open(work / f"{name}.stderr", "w") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, env=env)
        rss = []
        while proc.poll() is None:
            log = out / "log.jsonl"
            rss.append((time.perf_counter() - start, rss_tree_mb(proc.pid), log.stat().st_size if log.exists() else 0))
            time.sleep(1.0)
    if proc.returncode != 0:
        raise SystemExit(f"[{name}] training failed (exit {proc.returncode}); see {work / f'{name}.stderr'}")
    records = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    epochs = [r for r in records if r["event"] == "epoch"]
    trains = [r for r in records if r["event"] == "train"]
    last = epochs[-1]
    # the training phase: after the first 20 s, until the log holds the epoch's last train record (validation,
    # which scores every candidate, comes after it and peaks higher)
    text = (out / "log.jsonl").read_text()
    train_bytes = len(text[: text.rfind('"event": "train"')].encode())
    steady = [v for t, v, size in rss if t > 20.0 and size <= train_bytes] or [v for _, v, _ in rss]
    third = max(1, len(steady) // 3)
    return {
        "name": name,
        "ranks": nproc,
        "threads_per_rank": 2 // nproc,
        "seed": seed,
        "wall_s": time.perf_counter() - start,
        "samples_per_s": sum(e["samples_per_s"] for e in epochs) / len(epochs),
        "samples_per_s_per_process": sum(e["samples_per_s"] for e in epochs) / len(epochs) / nproc,
        "loader_wait_share": sum(r["loader_wait_share"] for r in trains) / max(1, len(trains)),
        "rss_mb": {  # medians over the first and the last third of the training phase; the largest of the whole run
            "first_third": float(sorted(steady[:third])[len(steady[:third]) // 2]),
            "last_third": float(sorted(steady[-third:])[len(steady[-third:]) // 2]),
            "max": max(v for _, v, _ in rss),
        },
        "rss_series": [(t, v) for t, v, _ in rss],
        "val": {k: last[k] for k in last if k.startswith("val_")},
    }


def noise(runs: list[dict]) -> dict[str, dict[str, float]]:
    """Per validation metric: the mean of the 1-rank and of the 2-rank runs, their difference, and the largest
    difference between two runs of the same kind (other seeds: other initial weights and data order)."""
    out = {}
    for k in VAL_KEYS:
        one = [r["val"][k] for r in runs if r["ranks"] == 1 and k in r["val"]]
        two = [r["val"][k] for r in runs if r["ranks"] == 2 and k in r["val"]]
        if not one or not two:
            continue
        spread = max(max(one) - min(one), max(two) - min(two))
        m1, m2 = sum(one) / len(one), sum(two) / len(two)
        out[k] = {"one_rank": m1, "two_ranks": m2, "difference": m2 - m1, "seed_spread": spread}
    return out


def projection(args, flops: float, loader: dict, cpu_rate: float) -> dict:
    gpu_compute = args.gpu_tflops * 1e12 / flops
    gpu_loader = loader["samples_per_s"] * args.loader_cores
    rate = args.gpu_samples_per_s or min(gpu_compute, gpu_loader)
    hours = PAPER_EPOCHS * args.waymo_samples / (PAPER_GPUS * rate) / 3600
    return {
        "assumption": (
            f"per GPU {rate:.0f} samples/s = "
            + (
                "measured (--gpu-samples-per-s)"
                if args.gpu_samples_per_s
                else f"min({args.gpu_tflops:g} TFLOP/s achieved / {flops / 1e9:.2f} GFLOP per sample = "
                f"{gpu_compute:.0f}, loader {loader['samples_per_s']:.1f} samples/s per core x "
                f"{args.loader_cores} cores = {gpu_loader:.0f})"
            )
        ),
        "waymo_samples": args.waymo_samples,
        "gpu_samples_per_s": rate,
        "hours_8_gpus": hours,
        "cpu_hours_this_machine": PAPER_EPOCHS * args.waymo_samples / cpu_rate / 3600,
    }


def plot_rss(runs: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for r in runs:
        t, v = zip(*r["rss_series"])
        ax.plot(t, v, label=f"{r['name']} ({r['ranks']} rank{'s' * (r['ranks'] > 1)})")
    ax.set_xlabel("time since launch (s)")
    ax.set_ylabel("resident memory, process tree (MB)")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def render(doc: dict) -> str:
    lines = [
        f"# Training throughput ({doc['date']}, {doc['machine']})",
        "",
        f"Recipe: vehicle, the shipped pack's CPU recipe (`{doc['recipe']}`), {doc['epochs']} epoch(s) over "
        f"{doc['scenes']} synthetic scenes as Waymo TFRecords (streamed), {doc['precision']}, one DataLoader worker "
        "per rank; validation "
        f"on {doc['val_scenes']} scenes. Command: `{doc['command']}`",
        "",
        f"Loader alone (one shard, one core): {doc['loader']['samples_per_s']:.1f} samples/s "
        f"({doc['loader']['scenes_per_s']:.1f} scenes/s).",
        "",
        "| run | ranks x threads | samples/s | per process | loader share | RSS first / last third, max (MB) | "
        + " | ".join(VAL_KEYS)
        + " |",
        "|---" * (6 + len(VAL_KEYS)) + "|",
    ]
    for r in doc["runs"]:
        m = r["rss_mb"]
        vals = " | ".join(f"{r['val'].get(k, float('nan')):.3f}" for k in VAL_KEYS)
        lines.append(
            f"| {r['name']} | {r['ranks']} x {r['threads_per_rank']} | {r['samples_per_s']:.1f} | "
            f"{r['samples_per_s_per_process']:.1f} | {100 * r['loader_wait_share']:.1f} % | "
            f"{m['first_third']:.0f} / {m['last_third']:.0f}, {m['max']:.0f} | {vals} |"
        )
    lines += [
        "",
        "Same recipe, 1 rank against 2 ranks (means over the seeds), against the spread between seeds of one kind:",
        "",
        "| metric | 1 rank | 2 ranks | difference | largest seed-to-seed difference |",
        "|---|---|---|---|---|",
    ]
    for k, v in doc["noise"].items():
        lines.append(
            f"| {k} | {v['one_rank']:.3f} | {v['two_ranks']:.3f} | {v['difference']:+.3f} | {v['seed_spread']:.3f} |"
        )
    p = doc["projection"]
    lines += [
        "",
        f"Training FLOPs per sample of the paper's recipe (hidden 128, every candidate; forward + backward): "
        f"{doc['flops_per_sample'] / 1e9:.2f} GFLOP.",
        "",
        f"Projection, the paper's recipe ({PAPER_EPOCHS} epochs x {p['waymo_samples']} vehicle targets) on "
        f"{PAPER_GPUS} GPUs: **{p['hours_8_gpus']:.1f} h**, assuming {p['assumption']}. The CPU recipe on this "
        f"machine (2 ranks) would take {p['cpu_hours_this_machine']:.0f} h for the same samples.",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", type=int, default=2000)
    ap.add_argument("--val-scenes", type=int, default=200)
    ap.add_argument("--data", type=Path, help="Folder with train/ and val/ TFRecords [a temporary folder]")
    ap.add_argument("--epochs", type=int, default=1)
    ap.add_argument("--precision", choices=("fp32", "bf16"), default="fp32")
    ap.add_argument("--seeds", type=int, default=2, help="Runs of each kind, seeds 0..N-1 (their spread is the noise)")
    ap.add_argument("--val-decode-scenes", type=int, default=64)
    # 487k training scenarios x 3.5 vehicle targets each (the recorded Waymo scenes here: 3.4 to 4.7)
    ap.add_argument("--waymo-samples", type=int, default=1_700_000, help="Vehicle targets of the Waymo train split")
    ap.add_argument("--gpu-tflops", type=float, default=20.0, help="Assumed achieved TFLOP/s per GPU")
    ap.add_argument("--loader-cores", type=int, default=12, help="CPU cores feeding each GPU")
    ap.add_argument("--gpu-samples-per-s", type=float, help="Measured per-GPU training samples/s (replaces the FLOPs)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/training")
    ap.add_argument("--smoke", action="store_true", help="24 + 8 scenes, no noise runs: checks the script (CI)")
    args = ap.parse_args(argv)
    if args.smoke:
        args.scenes, args.val_scenes, args.seeds, args.val_decode_scenes = 24, 8, 1, 2
    args.out.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="densetnt-training-"))
    train_dir, val_dir = make_data(args.data or work / "data", args.scenes, args.val_scenes)
    loader = loader_rate(train_dir, min(40, args.scenes - 1))
    print(f"loader alone: {loader['samples_per_s']:.1f} samples/s on one core", file=sys.stderr)
    flops = flops_per_sample(train_dir)
    runs = []
    for seed in range(args.seeds):
        runs.append(train_run(f"one-seed{seed}", 1, seed, args, train_dir, val_dir, work))
        runs.append(train_run(f"ddp-seed{seed}", 2, seed, args, train_dir, val_dir, work))
    doc = {
        "date": time.strftime("%Y-%m-%d"),
        "machine": f"{cpu_name()}, {os.cpu_count()} cores",
        "command": "python benchmarks/training.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        "scenes": args.scenes,
        "val_scenes": args.val_scenes,
        "epochs": args.epochs,
        "recipe": " ".join(recipe_args()),
        "precision": args.precision,
        "loader": loader,
        "flops_per_sample": flops,
        "runs": runs,
        "projection": projection(args, flops, loader, runs[1]["samples_per_s"]),
        "noise": noise(runs),
    }
    (args.out / "training.json").write_text(json.dumps(doc, indent=1) + "\n")
    (args.out / "training.md").write_text(render(doc))
    plot_rss(runs, args.out / "rss.png")
    print(render(doc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
