"""How real is the synthetic world? The same statistics on N synthetic scenes and on every real scene.

    python benchmarks/realism.py [-n 200] [--seed 0] [--data ../shared/data] [--out benchmarks/results/realism]

Statistics (all moving tracks, not only targets; a track moves when it covers >= 2 m while valid):
speed, longitudinal acceleration and yaw rate (centred differences over +-0.2 s), lateral distance and
heading error to the nearest same-direction lane centreline (vehicles), the share of futures that turn
(> 30 deg) over 8 s (Waymo) / 6 s (AV2), the lateral spread of final positions in the target frame for
vehicles at 4-15 m/s (futures given similar histories), and map statistics (lane segment length, lane
width, junction lanes per km of lane). Writes realism.md (quantile table) and realism.png (histograms).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from densetnt.synth import SynthConfig, generate_scene
from densetnt_rt.scene import Scene

ROOT = Path(__file__).resolve().parents[1]
HALF_WINDOW = 2  # steps each side for finite differences (0.2 s at 10 Hz)
CHECKED = ("speed_mps", "accel_mps2", "yaw_rate_radps", "lane_offset_m")
TYPES = ("vehicle", "pedestrian", "cyclist")


def real_scenes(data: Path) -> dict[str, list[Scene]]:
    """Real scenes by source ("waymo", "av2"), read with the project's readers; empty when unavailable."""
    out: dict[str, list[Scene]] = {"waymo": [], "av2": []}
    try:
        from densetnt.readers import av2, waymo
    except ImportError as e:  # readers not installed
        print(f"readers unavailable ({e}); synthetic statistics only", file=sys.stderr)
        return out
    for name, mod, sub in (("waymo", waymo, ["waymo"]), ("av2", av2, ["av2", "av2_sensor"])):
        for folder in sub:
            if (data / folder).is_dir():
                for f in mod.find_inputs([data / folder]):
                    out[name].extend(mod.read_file(f))
    return out


def moving_tracks(scene: Scene):
    for t in scene.tracks:
        v = t.valid
        if t.type in TYPES and v.sum() >= 2 * HALF_WINDOW + 2:
            xy = t.states[v, :2]
            if np.hypot(*(xy.max(0) - xy.min(0))) >= 2.0:
                yield t


def kinematics(scene: Scene, stats: dict) -> None:
    """Speed, longitudinal acceleration, yaw rate per valid step of moving tracks (centred differences)."""
    h, dt = HALF_WINDOW, scene.dt_s
    for t in moving_tracks(scene):
        s = t.states
        v = t.valid
        speed = np.hypot(s[:, 3], s[:, 4])
        ok = v[2 * h :] & v[: -2 * h]
        mid = slice(h, len(v) - h)
        acc = (speed[2 * h :] - speed[: -2 * h]) / (2 * h * dt)
        yaw = np.angle(np.exp(1j * (s[2 * h :, 2] - s[: -2 * h, 2]))) / (2 * h * dt)
        fast = speed[mid] > (2.0 if t.type == "vehicle" else 0.8)
        stats[("speed_mps", t.type)].extend(speed[v])
        stats[("accel_mps2", t.type)].extend(acc[ok & v[mid]])
        stats[("yaw_rate_radps", t.type)].extend(yaw[ok & v[mid] & fast])


def lane_offsets(scene: Scene, stats: dict) -> None:
    """Distance and heading error to the nearest lane segment within 45 degrees of the vehicle's heading."""
    segs = [(lane.centerline[:-1], lane.centerline[1:]) for lane in scene.map.lanes
            if lane.type in ("vehicle", "bus") and len(lane.centerline) > 1]
    if not segs:
        return
    a = np.concatenate([s[0] for s in segs])
    b = np.concatenate([s[1] for s in segs])
    d = b - a
    seg_h = np.arctan2(d[:, 1], d[:, 0])
    dd = np.maximum((d**2).sum(1), 1e-9)
    for t in moving_tracks(scene):
        if t.type != "vehicle":
            continue
        idx = np.flatnonzero(t.valid)[::5]
        st = t.states[idx]
        st = st[np.hypot(st[:, 3], st[:, 4]) > 1.0]
        if len(st) == 0:
            continue
        p = st[:, :2]
        u = np.clip(((p[:, None, :] - a[None]) * d[None]).sum(-1) / dd[None], 0.0, 1.0)
        dist = np.hypot(*(a[None] + u[..., None] * d[None] - p[:, None, :]).transpose(2, 0, 1))
        err = np.abs(np.angle(np.exp(1j * (st[:, 2:3] - seg_h[None]))))
        dist = np.where(err < np.pi / 4, dist, np.inf)
        j = np.argmin(dist, axis=1)
        best = dist[np.arange(len(p)), j]
        ok = best < 10.0
        stats[("lane_offset_m", "vehicle")].extend(best[ok])
        stats[("heading_error_rad", "vehicle")].extend(err[np.arange(len(p)), j][ok])
        stats[("off_lane_share", "vehicle")].extend((~ok).astype(float))


def futures(scene: Scene, stats: dict, horizon_steps: int, tag: str) -> None:
    """Turn share and final lateral offset (target frame) over the horizon, moving vehicles."""
    c = scene.current_index
    end = c + horizon_steps
    if scene.num_steps <= end:
        return
    for t in moving_tracks(scene):
        if t.type != "vehicle" or not (t.valid[c] and t.valid[end]):
            continue
        s0, s1 = t.states[c], t.states[end]
        speed = float(np.hypot(s0[3], s0[4]))
        disp = s1[:2] - s0[:2]
        if np.hypot(*disp) < 5.0:
            continue
        turn = abs(np.angle(np.exp(1j * (s1[2] - s0[2])))) > np.deg2rad(30)
        stats[(f"turn_share_{tag}", "vehicle")].append(float(turn))
        if 4.0 <= speed <= 15.0:
            h = s0[2]
            lateral = -np.sin(h) * disp[0] + np.cos(h) * disp[1]
            stats[(f"final_lateral_{tag}_m", "vehicle")].append(abs(float(lateral)))


def map_stats(scene: Scene, stats: dict) -> None:
    lanes = [ln for ln in scene.map.lanes if ln.type in ("vehicle", "bus")]
    length = np.array([np.hypot(*np.diff(ln.centerline, axis=0).T).sum() for ln in lanes])
    stats[("lane_length_m", "map")].extend(length)
    by_id = {ln.id: ln for ln in lanes}
    for ln in lanes:
        width = ln.width_m if ln.width_m is not None else _neighbour_width(ln, by_id)
        if width is not None and not ln.is_intersection:
            stats[("lane_width_m", "map")].append(width)
    inter = sum(l for ln, l in zip(lanes, length) if ln.is_intersection)
    stats[("junction_lane_share", "map")].append(inter / max(length.sum(), 1e-9))


def _neighbour_width(lane, by_id) -> float | None:
    """Centre-to-centre distance to a left or right neighbour at the middle of the lane (a width estimate)."""
    mid = lane.centerline[len(lane.centerline) // 2]
    for nid in lane.left_neighbors + lane.right_neighbors:
        other = by_id.get(nid)
        if other is not None:
            dist = float(np.min(np.hypot(*(other.centerline - mid).T)))
            if 2.0 < dist < 6.0:
                return dist
    return None


def collect(scenes: list[Scene]) -> dict:
    stats: dict = defaultdict(list)
    for sc in scenes:
        kinematics(sc, stats)
        lane_offsets(sc, stats)
        futures(sc, stats, 80, "8s")
        futures(sc, stats, 60, "6s")
        map_stats(sc, stats)
    return stats


def quantiles(values) -> tuple[float, float, float] | None:
    if len(values) < 5:
        return None
    return tuple(float(x) for x in np.percentile(values, [10, 50, 90]))


def table(synth: dict, real: dict[str, dict], pooled: dict) -> str:
    keys = sorted(set(synth) | set(pooled), key=lambda k: (k[1], k[0]))
    head = "| statistic | type | synthetic p10 / p50 / p90 | " + " | ".join(
        f"{n} p10 / p50 / p90" for n in real) + " | real (pooled) | inside pooled 10-90 | inside per-source 10-90 envelope |"
    lines = [head, "|" + "---|" * (6 + len(real))]
    for key in keys:
        if key[0].startswith("turn_share") or key[0] in ("off_lane_share", "junction_lane_share"):
            cells = [_mean(d.get(key, [])) for d in [synth, *real.values(), pooled]]
            lines.append(f"| {key[0]} (mean) | {key[1]} | " + " | ".join(cells) + " | | |")
            continue
        qs = [quantiles(d.get(key, [])) for d in [synth, *real.values(), pooled]]
        checks = ["", ""]
        sources = [q for q in qs[1:-1] if q]
        if key[0] in CHECKED and qs[0] and qs[-1]:
            checks[0] = _inside(qs[0], qs[-1][0], qs[-1][2])
            checks[1] = _inside(qs[0], min(q[0] for q in sources), max(q[2] for q in sources))
        cells = [" / ".join(f"{x:.2f}" for x in q) if q else "-" for q in qs]
        lines.append(f"| {key[0]} | {key[1]} | " + " | ".join(cells) + f" | {checks[0]} | {checks[1]} |")
    return "\n".join(lines)


def _inside(q: tuple[float, float, float], lo: float, hi: float) -> str:
    return "yes" if lo <= q[0] and q[2] <= hi else "NO"


def _mean(values) -> str:
    return f"{np.mean(values):.3f} (n={len(values)})" if len(values) else "-"


def histograms(synth: dict, pooled: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("speed_mps", "vehicle", (0, 25)), ("accel_mps2", "vehicle", (-5, 5)),
              ("yaw_rate_radps", "vehicle", (-0.8, 0.8)), ("lane_offset_m", "vehicle", (0, 3)),
              ("heading_error_rad", "vehicle", (0, 0.4)), ("speed_mps", "pedestrian", (0, 3)),
              ("accel_mps2", "pedestrian", (-2, 2)), ("yaw_rate_radps", "pedestrian", (-2, 2)),
              ("lane_length_m", "map", (0, 120))]
    fig, axes = plt.subplots(3, 3, figsize=(13, 10))
    for ax, (name, kind, rng) in zip(axes.ravel(), panels):
        bins = np.linspace(*rng, 41)
        for data, label, color in ((synth, "synthetic", "tab:blue"), (pooled, "real", "tab:orange")):
            vals = np.clip(np.asarray(data.get((name, kind), [])), *rng)
            if len(vals):
                ax.hist(vals, bins=bins, density=True, alpha=0.5, label=f"{label} (n={len(vals)})", color=color)
        ax.set_title(f"{name} ({kind})", fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=200, help="number of synthetic scenes")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "realism")
    ap.add_argument("--scenes-png", action="store_true", help="also draw 6 synthetic scenes to scenes.png")
    args = ap.parse_args(argv)
    cfg = SynthConfig()
    t0 = time.perf_counter()
    synth_scenes = [generate_scene(args.seed + k, cfg) for k in range(args.n)]
    rate = args.n / (time.perf_counter() - t0)
    real = real_scenes(args.data)
    synth = collect(synth_scenes)
    per_source = {name: collect(sc) for name, sc in real.items() if sc}
    pooled = collect([s for sc in real.values() for s in sc])
    text = table(synth, per_source, pooled)
    counts = ", ".join(f"{name}: {len(sc)}" for name, sc in real.items())
    header = (f"# Realism: synthetic vs real scenes\n\nsynthetic: {args.n} scenes (seed {args.seed}, "
              f"{rate:.1f} scenes/s generated on one core); real: {counts}\n\n")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "realism.md").write_text(header + text + "\n")
    histograms(synth, pooled, args.out / "realism.png")
    if args.scenes_png:
        from densetnt.synth.preview import save_grid

        save_grid(synth_scenes[:6], args.out / "scenes.png")
    print(header + text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
