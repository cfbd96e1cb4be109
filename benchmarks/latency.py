"""CPU latency of the runtime on two cores, per stage and end to end, against the same models and the same numpy
pipeline with eager PyTorch in place of onnxruntime, in one run.

    python benchmarks/latency.py [--pack DIR | --bundle DIR | --checkpoint CKPT] [--set KEY=VALUE] [--runs 100]
                                 [--runs-multi N] [--throughput-scenes 500] [--out DIR] [--smoke]

The models: the shipped pack as deployed (each target on its type's bundle; onnxruntime runs the bundles'
graphs, eager torch the weights.npz they were exported from), another pack the same way (--pack), or one model for every target: another bundle
(--bundle) or a vehicle training checkpoint (--checkpoint), exported by this run so that torch and onnxruntime
run identical weights; --smoke uses seeded random weights in a tiny version of the pack's vehicle architecture.
Decoded with each source's decode section plus --set overrides. Cases: the real Waymo fixture scene
(../shared/data, converted) when present, and
a synthetic scene whose map is tiled to roughly 50, 200, 800 and 3000 lane polylines with 10 to 250 agents;
1 target and 8 targets each. Reported per case and backend: end to end (in-memory scene to world-frame
predictions) p50 / p90 / p99 / min / max over --runs timed runs after warm-up, p50 of every stage (scene load =
JSON parse and validation of the scene file; vectorise; goal sampling; encoder; scorer at 3 / 5 / 8 s; NMS and
set ranking; completer; back-transform), the torch / onnxruntime ratio, the FLOPs of each graph call (counted
by torch's FlopCounterMode from the shapes) and the fraction of the measured fp32 matmul peak they reach.
Also: streaming, the next frame of a StreamingPredictor (the first scene's next steps, up to 30) against a cold
prediction of the same frame, interleaved (onnxruntime); cold start (process start to first prediction on one scene) and peak RSS of `densetnt-rt predict` and of
the same with torch; throughput of `densetnt-rt predict` on a folder of scenes with 1 and 2 workers.
Writes latency.json, latency.md and latency.png (end-to-end p50 against map size) to --out.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "2")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "2")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from common import ROOT, cpu_name  # noqa: E402
from latency_backends import build_backends, graph_flops, models_line  # noqa: E402
from latency_cases import Case, make_cases  # noqa: E402
from latency_report import plot_curve, render  # noqa: E402

from densetnt.realdata import real_data_root  # noqa: E402

STAGES = (
    "vectorise",
    "goal sampling",
    "encoder",
    "scorer 3s",
    "scorer 5s",
    "scorer 8s",
    "nms + ranking",
    "completer",
    "back-transform",
)


def pin_two_cores() -> str:
    """Pin this process (and its children) to two cores where the OS allows; returns what was done."""
    if hasattr(os, "sched_setaffinity"):
        cores = sorted(os.sched_getaffinity(0))[:2]
        os.sched_setaffinity(0, cores)
        return f"pinned to cores {cores}"
    return "not pinned (no sched_setaffinity)"


def percentiles(ms: list[float]) -> dict[str, float]:
    a = np.asarray(ms)
    return {
        "p50": float(np.percentile(a, 50)),
        "p90": float(np.percentile(a, 90)),
        "p99": float(np.percentile(a, 99)),
        "min": float(a.min()),
        "max": float(a.max()),
        "runs": len(a),
    }


def time_case(predictor, case: Case, runs: int, warmup: int) -> dict:
    """End-to-end and per-stage milliseconds of ``predictor.predict(case.scene)``."""
    from densetnt_rt.timing import NO_TIMER, StageTimer

    for _ in range(warmup):
        predictor.predict(case.scene)
    timer = StageTimer()
    predictor.timer = timer
    e2e, stages = [], {s: [] for s in STAGES}
    try:
        for _ in range(runs):
            timer.reset()
            start = time.perf_counter()
            predictor.predict(case.scene)
            e2e.append((time.perf_counter() - start) * 1e3)
            for s in STAGES:
                stages[s].append(timer.seconds.get(s, 0.0) * 1e3)
    finally:
        predictor.timer = NO_TIMER
    return {"e2e_ms": percentiles(e2e), "stage_p50_ms": {s: float(np.median(v)) for s, v in stages.items()}}


def time_stream(predictor, case: Case, runs: int) -> dict:
    """The next frame of a :class:`StreamingPredictor` against a cold ``predictor.predict`` of the same frame,
    interleaved: frames at successive current steps of ``case.scene`` (the same map object; targets valid at each
    step), the stream warmed on the first. p50 ms of each and the median of the paired ratios."""
    from densetnt_rt import StreamingPredictor
    from densetnt_rt.scene.frames import frames_at

    scene = case.scene
    steps = [c for c in range(scene.current_index, scene.num_steps) if c - scene.current_index <= runs]
    frames = frames_at(scene, steps, same_targets=True)
    ids = frames[0].targets
    stream = StreamingPredictor(predictor)
    stream.predict(frames[0])
    predictor.predict(frames[0])
    cold, warm = [], []
    for frame in frames[1:]:
        start = time.perf_counter()
        predictor.predict(frame)
        cold.append((time.perf_counter() - start) * 1e3)
        start = time.perf_counter()
        stream.predict(frame)
        warm.append((time.perf_counter() - start) * 1e3)
    ratio = float(np.median(np.asarray(warm) / np.asarray(cold)))
    return {
        "targets": len(ids),
        "cold_p50_ms": float(np.median(cold)),
        "next_p50_ms": float(np.median(warm)),
        "ratio": ratio,
        "frames": len(cold),
    }


def time_load(case: Case, runs: int, work: Path) -> dict[str, float]:
    from densetnt_rt.scene import load_scene, save_scene

    path = work / f"{case.name}.json"
    save_scene(case.scene, path)
    ms = []
    for _ in range(runs):
        start = time.perf_counter()
        load_scene(path)
        ms.append((time.perf_counter() - start) * 1e3)
    return {**percentiles(ms), "bytes": path.stat().st_size}


def gemm_gflops(m: int, k: int, n: int, seconds: float = 0.2) -> float:
    """Best fp32 GFLOP/s of numpy's BLAS on an (m, k) @ (k, n) product on this process's threads, over 7 timed
    batches of about ``seconds`` / 7 each."""
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((m, k), dtype=np.float32), rng.standard_normal((k, n), dtype=np.float32)
    out = np.empty((m, n), dtype=np.float32)
    np.matmul(a, b, out=out)
    flop = 2.0 * m * k * n
    start = time.perf_counter()
    np.matmul(a, b, out=out)
    reps = max(1, int(seconds / 7 / max(time.perf_counter() - start, 1e-6)))
    best = 0.0
    for _ in range(7):
        start = time.perf_counter()
        for _ in range(reps):
            np.matmul(a, b, out=out)
        best = max(best, flop * reps / (time.perf_counter() - start) / 1e9)
    return best


def matmul_peak_gflops() -> float:
    """Best fp32 GFLOP/s of a 1024^3 numpy matmul on this process's threads (the achievable peak)."""
    return gemm_gflops(1024, 1024, 1024, seconds=1.0)


def product_rates(shapes: dict[str, int], hidden: int) -> dict[str, dict]:
    """numpy's BLAS on the graphs' main products for a target of ``shapes`` (P polylines of V vectors, G
    candidates at 8 s) and hidden size ``hidden``: {name: {"mkn": [m, k, n], "gflops": rate}}. Those products
    with nothing between them are the most any runtime gets from the shapes."""
    p, v, g, h = shapes["P"], shapes["V"], shapes["G"], hidden
    products = {
        "sub-graph MLP (P V, H) @ (H, H)": (p * v, h, h),
        "sub-graph qkv (P V, H) @ (H, 3H)": (p * v, h, 3 * h),
        "global q k^T (P, H) @ (H, P)": (p, h, p),
        "global attention x V (P, P) @ (P, H)": (p, p, h),
        "goal-to-map q k^T (G, H) @ (H, P)": (g, h, p),
        "goal-to-map attention x V (G, P) @ (P, H)": (g, p, h),
    }
    return {name: {"mkn": list(mkn), "gflops": gemm_gflops(*mkn)} for name, mkn in products.items()}


def run_measured(cmd: list[str]) -> tuple[float, float]:
    """(wall seconds, peak RSS MB) of a child process. The peak is the child's own VmHWM, polled from /proc
    (the rusage of a child would report this benchmark's own size: Linux keeps the high-water mark across
    fork and exec)."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    status = Path(f"/proc/{proc.pid}/status")
    peak_kb = 0
    while proc.poll() is None:
        try:
            for line in status.read_text().splitlines():
                if line.startswith("VmHWM:"):
                    peak_kb = max(peak_kb, int(line.split()[1]))
        except (OSError, ValueError):
            pass
        time.sleep(0.005)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {proc.stderr.read().decode()[-500:]}")
    return wall, peak_kb / 1024


TORCH_COLD = """
import sys, torch
from pathlib import Path
torch.set_num_threads(2)
from densetnt.model import DenseTNT, ModelConfig
from densetnt.train.config import DataConfig
from densetnt.train.evaluation import torch_spec
from densetnt_rt.model.manifest import read_manifest
from densetnt_rt.predictor import Predictor
from densetnt_rt.scene import load_scene
folder = Path(sys.argv[2])  # one bundle for every target, or a pack of one bundle per type
specs = {}
for agent, doc in torch.load(sys.argv[1], weights_only=True).items():
    model = DenseTNT(ModelConfig.from_dict(doc["model"])); model.load_state_dict(doc["state_dict"])
    one = folder / "model.json"
    m = read_manifest(one if one.is_file() else folder / agent / "model.json")
    data = DataConfig(agent_type=agent, vectoriser=m.vectoriser, goals=m.goals)
    specs[agent] = torch_spec(model.eval(), data, m.decode)
Predictor(specs).predict(load_scene(sys.argv[3]))
"""


def cold_start(bundle: Path, work: Path, case: Case, repeats: int = 3) -> dict[str, dict[str, float]]:
    """Process start to first prediction of one scene, and the process's peak RSS, best of ``repeats``."""
    from densetnt_rt.scene import save_scene

    scene = work / "cold" / "scene.json"
    save_scene(case.scene, scene)
    rt = shutil_which("densetnt-rt")
    cmds = {
        "onnxruntime (densetnt-rt predict)": [
            rt,
            "predict",
            str(scene),
            "--model",
            str(bundle),
            "-o",
            str(work / "cold" / "out.jsonl"),
        ],
        "torch eager": [sys.executable, "-c", TORCH_COLD, str(work / "torch_model.pt"), str(bundle), str(scene)],
    }
    out = {}
    for name, cmd in cmds.items():
        runs = [run_measured(cmd) for _ in range(repeats)]
        out[name] = {"seconds": min(r[0] for r in runs), "peak_rss_mb": max(r[1] for r in runs)}
    return out


def shutil_which(name: str) -> str:
    exe = Path(sys.executable).parent / name
    return str(exe) if exe.exists() else name


def throughput(bundle: Path, work: Path, n: int) -> dict[str, dict[str, float]]:
    """targets/s of `densetnt-rt predict` on n synthetic scenes with 1 and 2 worker processes."""
    from densetnt.synth import generate_scene
    from densetnt_rt.scene import save_scene

    folder = work / "throughput"
    for i in range(n):
        save_scene(generate_scene(210000 + i, target_type="vehicle"), folder / f"s{i:05d}.json.gz")
    out = {}
    for workers, threads in ((1, 2), (2, 1)):
        target_file = work / f"throughput_{workers}.jsonl"
        wall, rss = run_measured(
            [
                shutil_which("densetnt-rt"),
                "predict",
                str(folder),
                "--model",
                str(bundle),
                "-o",
                str(target_file),
                "--workers",
                str(workers),
                "--threads",
                str(threads),
            ]
        )
        targets = sum(len(json.loads(line)["predictions"]) for line in target_file.read_text().splitlines())
        out[f"{workers} worker(s) x {threads} thread(s)"] = {
            "scenes": n,
            "targets": targets,
            "seconds": wall,
            "targets_per_s": targets / wall,
            "peak_rss_mb": rss,
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100, help="timed runs per case and backend")
    ap.add_argument("--runs-multi", type=int, help="timed runs of the 8-target cases [--runs]")
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument(
        "--throughput-scenes", type=int, default=500, help="scenes for `densetnt-rt predict`'s throughput (0: skip it)"
    )
    src = ap.add_mutually_exclusive_group()
    src.add_argument("--bundle", type=Path, help="a vehicle bundle with weights.npz (default: the shipped pack's)")
    src.add_argument("--checkpoint", type=Path, help="a vehicle training checkpoint instead of a bundle")
    src.add_argument("--pack", type=Path, help="a pack timed as deployed, like the shipped one (default: that)")
    ap.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="decode override, as `densetnt export --set`",
    )
    ap.add_argument("--smoke", action="store_true", help="seconds: a tiny model, 2 cases, 3 runs (for CI)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "latency")
    args = ap.parse_args()
    if args.throughput_scenes < 0:
        ap.error(f"--throughput-scenes: {args.throughput_scenes} is below 0")
    if args.smoke:
        args.runs, args.warmup, args.throughput_scenes = 3, 1, 2
    start = time.perf_counter()
    import torch

    torch.set_num_threads(2)
    pinned = pin_two_cores()
    with tempfile.TemporaryDirectory(prefix="densetnt-latency-") as tmp:
        work = Path(tmp)
        sources = (args.checkpoint, args.bundle, args.smoke, args.sets, args.pack)
        predictors, models, bundle = build_backends(work, *sources)
        cases = make_cases(real_data_root(), smoke=args.smoke)
        result = {"machine": machine(pinned), "args": {k: str(v) for k, v in vars(args).items()}, "cases": {}}
        result["models"] = models_line(bundle, models, args.smoke)
        rows = {c.name: {"info": c.info, "scene_load_ms": time_load(c, args.runs, work), "backends": {}} for c in cases}
        # backend by backend, onnxruntime first: torch's OpenMP threads spin for a while after each op and
        # would take the two cores from onnxruntime's threads if the two ran interleaved
        for name, p in predictors.items():
            for case in cases:
                print(f"{case.name}: {name}", file=sys.stderr, flush=True)
                runs = args.runs if case.info["targets"] == 1 else (args.runs_multi or args.runs)
                rows[case.name]["backends"][name] = time_case(p, case, runs, args.warmup)
        ort = predictors["onnxruntime"]
        stream_cases = [c for c in cases if c.name.startswith(cases[0].name.split(",")[0])]  # the first scene's
        result["streaming"] = {c.name: time_stream(ort, c, min(args.runs, 30)) for c in stream_cases}
        for case in cases:
            rows[case.name]["flops"], rows[case.name]["shapes"] = graph_flops(models, predictors["torch eager"], case)
        result["cases"] = rows
        result["matmul_peak_gflops"] = matmul_peak_gflops()
        first = next(c.name for c in cases if {"P", "V", "G"} <= set(rows[c.name]["shapes"]))  # a vehicle's
        result["products"] = {
            "case": first,
            "shapes": rows[first]["shapes"],
            "rates": product_rates(rows[first]["shapes"], models["vehicle"].config.hidden_size),
        }
        result["cold_start"] = cold_start(bundle, work, cases[0], 1 if args.smoke else 3)
        if args.throughput_scenes > 0:
            result["throughput"] = throughput(bundle, work, args.throughput_scenes)
    result["seconds"] = time.perf_counter() - start
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "latency.json").write_text(json.dumps(result, indent=1) + "\n")
    md = render(result, STAGES)
    (args.out / "latency.md").write_text(md + "\n")
    plot_curve(result, args.out / "latency.png")
    print(md)
    print(f"done in {result['seconds'] / 60:.1f} min; wrote {args.out}")


def machine(pinned: str) -> dict[str, str]:
    cpu = cpu_name()
    import onnxruntime
    import torch

    return {
        "cpu": cpu,
        "cores_visible": str(os.cpu_count()),
        "pinning": pinned,
        "python": platform.python_version(),
        "onnxruntime": onnxruntime.__version__,
        "torch": torch.__version__,
        "numpy": np.__version__,
    }


if __name__ == "__main__":
    main()
