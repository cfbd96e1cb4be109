"""Counts and time per target of vectorisation and dense goal sampling, on the real Waymo fixtures (converted
on the fly when ../shared/data is present) and on a large synthetic grid city.

    python benchmarks/vectorise_goals.py [--repeats 20]

Prints a markdown table: scene, lanes, per-target polylines / goals, and median / p90 milliseconds of
prepare_scene (once per scene), vectorise_targets and sample_goals (per target).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from densetnt.realdata import real_data_location
from densetnt_rt.goals import GoalConfig, sample_goals
from densetnt_rt.scene import Lane, MapData, Scene, Track
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene, vectorise_targets

ROOT = Path(__file__).resolve().parents[1]

SHARED = real_data_location()  # $DENSETNT_REAL_DATA or ../shared/data beside the checkout


def grid_city(blocks: int = 12, block_m: float = 60.0, lanes_each_way: int = 2) -> Scene:
    """A Manhattan grid of two-way streets cut into one lane segment per block, with cars on them."""
    lanes, tracks = [], []
    span = blocks * block_m
    for axis in (0, 1):
        for street in range(blocks + 1):
            for lane_i in range(lanes_each_way * 2):
                offset = (lane_i - lanes_each_way + 0.5) * 3.6
                sign = 1 if lane_i >= lanes_each_way else -1
                for blk in range(blocks):
                    a = np.array([blk * block_m, street * block_m + offset])
                    b = a + [block_m, 0.0]
                    if sign < 0:
                        a, b = b, a
                    pts = np.stack([a, b]) if axis == 0 else np.stack([a, b])[:, ::-1]
                    lanes.append(Lane(f"{axis}-{street}-{lane_i}-{blk}", pts, width_m=3.6))
    rng = np.random.default_rng(0)
    for i in range(250):
        lane = lanes[rng.integers(len(lanes))]
        d = lane.centerline[1] - lane.centerline[0]
        d = d / np.linalg.norm(d)
        start = lane.centerline[0] + d * rng.uniform(0, 40)
        v = d * rng.uniform(3, 12)
        t = np.arange(91)[:, None] * 0.1
        xy = start + t * v
        st = np.column_stack([xy, np.full(91, np.arctan2(d[1], d[0])), np.tile(v, (91, 1)), np.ones(91)])
        tracks.append(Track(str(i), "vehicle", 4.5, 2.0, st))
    centre = np.array([span / 2, span / 2])
    order = np.argsort([np.linalg.norm(t.states[10, :2] - centre) for t in tracks])
    targets = tuple(tracks[i].id for i in order[:8])
    return Scene("grid-city", 0.1, 10, tuple(tracks), targets, MapData(lanes=tuple(lanes)))


def real_scenes() -> list[Scene]:
    if not SHARED.is_dir():
        return []
    from densetnt_rt.readers import waymo

    return [s for f in waymo.find_inputs([SHARED / "waymo"]) for s in waymo.read_file(f)]


def time_ms(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append((time.perf_counter() - t) * 1e3)
    return out


def measure(scene: Scene, repeats: int) -> dict:
    cfg = VectoriserConfig()
    prep = time_ms(lambda: prepare_scene(scene, cfg), repeats)
    prepared = prepare_scene(scene, cfg)
    tid = scene.targets[0]
    gcfg = GoalConfig.for_agent_type(scene.track(tid).type)
    vec = time_ms(lambda: vectorise_targets(prepared, [tid]), repeats)
    goals = time_ms(lambda: sample_goals(prepared, [tid], gcfg), repeats)
    batch = vectorise_targets(prepared, [tid])
    g = sample_goals(prepared, [tid], gcfg)
    p90 = lambda xs: float(np.percentile(xs, 90))  # noqa: E731
    return {
        "scene": scene.scenario_id,
        "lanes": len(scene.map.lanes),
        "polylines": int(batch.polyline_mask.sum()),
        "goals": int(g.mask.sum()),
        "prepare": (statistics.median(prep), p90(prep)),
        "vectorise": (statistics.median(vec), p90(vec)),
        "goals_ms": (statistics.median(goals), p90(goals)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    args = ap.parse_args()
    scenes = real_scenes() + [grid_city()]
    print(
        "| scene | lanes | polylines (target 0) | goals | prepare ms p50/p90 | vectorise ms p50/p90 | goals ms p50/p90 |"
    )
    print("|---|---|---|---|---|---|---|")
    for s in scenes:
        r = measure(s, args.repeats)
        f = lambda t: f"{t[0]:.1f} / {t[1]:.1f}"  # noqa: E731
        print(
            f"| {r['scene']} | {r['lanes']} | {r['polylines']} | {r['goals']} | {f(r['prepare'])} | "
            f"{f(r['vectorise'])} | {f(r['goals_ms'])} |"
        )


if __name__ == "__main__":
    main()
