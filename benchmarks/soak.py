"""Soak: predict many scenes in one process and report resident memory at the start and the end.

    python benchmarks/soak.py [-n 10000] [--model BUNDLE_OR_PACK] [--scenes DIR]

Cycles through the scene files of --scenes (default: the runtime's example scenes), loading each file anew
(parse + validate + vectorise + three graph calls per target), and prints RSS every 10 % and a summary line.
"""

from __future__ import annotations

import argparse
import resource
import time
from pathlib import Path

from densetnt_rt.cli import find_scene_files
from densetnt_rt.predictor import Predictor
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
    args = ap.parse_args()
    files = find_scene_files((args.scenes,))
    predictor = Predictor.load(args.model)
    predictor.predict(load_scene(files[0]))  # warm-up: sessions and arenas allocated
    start_rss, start, targets = rss_mb(), time.perf_counter(), 0
    print(f"start: RSS {start_rss:.1f} MB")
    for i in range(args.n):
        targets += len(predictor.predict(load_scene(files[i % len(files)])))
        if (i + 1) % max(1, args.n // 10) == 0:
            print(f"{i + 1} scenes, {targets} targets: RSS {rss_mb():.1f} MB")
    end_rss = rss_mb()
    print(f"soak: {args.n} scenes, {targets} targets in {time.perf_counter() - start:.0f} s; RSS {start_rss:.1f} MB at "
          f"start, {end_rss:.1f} MB at the end ({end_rss - start_rss:+.1f} MB)")


if __name__ == "__main__":
    main()
