"""How often a target's TRUE future leaves the reach pruning's disks: the 3 s position against the disk around the
target, the 5 s one against the disk around the true 3 s position, the 8 s one around the true 5 s position (with
``reach_center=extrapolated``: the disks carried ahead by the true velocities, joined by ``reach_m`` around each
start), with the runtime's own radius and speed rules (densetnt_rt.pipeline.reach) and a bundle's decode config.

    python benchmarks/reach_coverage.py --data DIR [--data DIR ...] [--agent-type vehicle] [--real]
        [--bundle BUNDLE] [--set KEY=VALUE ...]

A target whose true position lies outside can still be predicted near it (NMS picks and the completer are not
confined), but no scored goal lies there. Prints the fraction outside per stage and in any stage.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from densetnt_rt.backend import DEFAULT_HORIZONS_S
from densetnt_rt.model.pack import default_pack, find_manifests
from densetnt_rt.pipeline import DecodeConfig
from densetnt_rt.pipeline.reach import extrapolated_centres, interval_speed_mps, reach_disks, reach_radius_m
from densetnt_rt.scene import Scene, load_scene


def true_stages(scenes: Iterable[Scene], agent_type: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Targets of ``agent_type`` with a valid current state and valid 3 / 5 / 8 s states: current velocities
    (T, 2), speeds (T,) and positions (T, 4, 2) now and at the three horizons (world frame)."""
    velocities, points = [], []
    for scene in scenes:
        c = scene.current_index
        steps = [round(h / scene.dt_s) for h in DEFAULT_HORIZONS_S]
        for tid in scene.targets:
            track = scene.track(tid)
            idx = [c] + [c + s for s in steps]
            if track.type != agent_type or idx[-1] >= len(track.states) or not track.valid[idx].all():
                continue
            velocities.append(track.states[c, 3:5])
            points.append(track.states[idx, :2])
    vel = np.array(velocities).reshape(-1, 2)
    return vel, np.linalg.norm(vel, axis=1), np.array(points).reshape(-1, 4, 2)


def outside(velocities: np.ndarray, speeds: np.ndarray, points: np.ndarray, cfg: DecodeConfig) -> dict[str, float]:
    """Fraction of the targets whose true position leaves each stage's reach, and any of them."""
    h = (0.0, *DEFAULT_HORIZONS_S)
    out, any_stage, v, vel = {}, np.zeros(len(speeds), bool), speeds, velocities
    for s in range(3):
        dt = h[s + 1] - h[s]
        if s > 0:
            v = interval_speed_mps(speeds, points[:, s - 1], points[:, s], h[s] - h[s - 1])
            vel = (points[:, s] - points[:, s - 1]) / (h[s] - h[s - 1])
        radius = reach_radius_m(cfg.reach_m, cfg.reach_speed_factor, v, dt, cfg.reach_accel_mps2)
        ahead = extrapolated_centres(points[:, s], vel, dt) if cfg.reach_center == "extrapolated" else None
        # each target's true position as the one candidate of its own row, through the runtime's reach rule
        one = (points[:, s + 1, None], np.ones((len(speeds), 1), bool), points[:, s, None], radius[:, None])
        centres = None if ahead is None else ahead[:, None]
        miss = ~reach_disks(*one, centres, cfg.reach_m)[:, 0, 0]
        out[f"{h[s + 1]:.0f}s"] = float(miss.mean()) if len(miss) else float("nan")
        any_stage |= miss
    out["any"] = float(any_stage.mean()) if len(any_stage) else float("nan")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, action="append", default=[], help="folder of densetnt.scene/1 files")
    ap.add_argument("--real", action="store_true", help="also the real Waymo scenes in ../shared/data")
    ap.add_argument("--agent-type", default="vehicle")
    ap.add_argument("--bundle", type=Path, default=None, help="bundle or pack (default: the shipped pack)")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="decode override KEY=VALUE (JSON value)")
    args = ap.parse_args()
    manifests = {m.agent_type: m for m in find_manifests(args.bundle or default_pack())}
    cfg = manifests[args.agent_type].decode
    cfg = dataclasses.replace(cfg, **{k: json.loads(v) for k, v in (kv.split("=", 1) for kv in args.sets)})
    sources = {str(d): [load_scene(f) for f in sorted(d.glob("*.json*"))] for d in args.data}
    if args.real:
        from densetnt.realdata import read_real_set

        sources["real Waymo"] = read_real_set("waymo")
        sources["waymo_gd tune half"] = read_real_set("waymo_gd_tune")
    print(
        f"reach {cfg.reach_m} m + {cfg.reach_speed_factor} v dt + {cfg.reach_accel_mps2} / 2 dt^2 "
        f"around the {'point ahead' if cfg.reach_center == 'extrapolated' else 'start'} "
        f"({args.agent_type})\n\n| scenes | targets | outside at 3s | 5s | 8s | any |\n|---|---|---|---|---|---|"
    )
    for name, scenes in sources.items():
        velocities, speeds, points = true_stages(scenes, args.agent_type)
        o = outside(velocities, speeds, points, cfg)
        print(f"| {name} | {len(speeds)} | {o['3s']:.3f} | {o['5s']:.3f} | {o['8s']:.3f} | {o['any']:.3f} |")


if __name__ == "__main__":
    main()
