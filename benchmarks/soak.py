"""Soak: predict many scenes in one process and report resident memory at the start and the end.

    python benchmarks/soak.py [-n 10000] [--model BUNDLE_OR_PACK] [--scenes DIR] [--targets-per-scene K]
                              [--out FILE]

Cycles through the scene files of --scenes (default: the runtime's example scenes), loading each file anew
(parse + validate + vectorise + the graph calls), predicting its first K targets (default: all), and prints
RSS every 10 % and a summary line; --out also writes them as JSON.
"""

from __future__ import annotations

import argparse
import json
import resource
import time
from dataclasses import replace
from pathlib import Path

from densetnt_rt.atomic import atomic_write_text
from densetnt_rt.predictor import Predictor
from densetnt_rt.readers.inputs import find_inputs, kind
from densetnt_rt.scene import load_scene

EXAMPLES = Path(__file__).resolve().parents[1] / "runtime" / "densetnt_rt" / "examples"


def rss_mb() -> float:
    """Current resident set size (MB), from /proc when available, else the peak."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=10000)
    ap.add_argument("--model", default=None)
    ap.add_argument("--scenes", default=str(EXAMPLES))
    ap.add_argument("--targets-per-scene", type=int, default=0, help="predict only the first K targets (0: all)")
    ap.add_argument("--out", type=Path, help="write the RSS trace and the summary as JSON here")
    args = ap.parse_args()
    files = [f for f in find_inputs((args.scenes,)) if kind(f) == "scene"]  # scene files (load_scene below)
    predictor = Predictor.load(args.model)
    predictor.predict(load_scene(files[0]))  # warm-up: sessions and arenas allocated
    start_rss, start, targets = rss_mb(), time.perf_counter(), 0
    trace = [(0, start_rss)]
    print(f"start: RSS {start_rss:.1f} MB")
    for i in range(args.n):
        scene = load_scene(files[i % len(files)])
        if args.targets_per_scene:
            scene = replace(scene, targets=scene.targets[: args.targets_per_scene])
        targets += len(predictor.predict(scene))
        if (i + 1) % max(1, args.n // 10) == 0:
            trace.append((i + 1, rss_mb()))
            print(f"{i + 1} scenes, {targets} targets: RSS {trace[-1][1]:.1f} MB", flush=True)
    end_rss, seconds = rss_mb(), time.perf_counter() - start
    print(
        f"soak: {args.n} scenes, {targets} targets in {seconds:.0f} s; RSS {start_rss:.1f} MB at "
        f"start, {end_rss:.1f} MB at the end ({end_rss - start_rss:+.1f} MB)"
    )
    if args.out:
        doc = {
            "scenes": args.n,
            "targets": targets,
            "seconds": seconds,
            "scene_files": len(files),
            "targets_per_scene": args.targets_per_scene or "all",
            "rss_mb_start": start_rss,
            "rss_mb_end": end_rss,
            "trace": trace,
        }
        args.out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.out, json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
