"""How real is the synthetic world? The same statistics on N synthetic scenes and on every real scene.

    python benchmarks/realism.py [-n 200] [--seed 0] [--data ../shared/data] [--out benchmarks/results/realism]

Statistics (all moving tracks, not only targets; a track moves when it covers >= 2 m while valid):
speed, longitudinal acceleration and yaw rate (centred differences over +-0.2 s), lateral distance and
heading error to the nearest same-direction lane centreline (vehicles), the share of futures that turn
(> 30 deg) over 8 s (Waymo) / 6 s (AV2), the lateral spread of final positions in the target frame for
vehicles at 4-15 m/s (futures given similar histories), and map statistics (lane segment length, lane
width, junction lanes per km of lane). Travel: for every vehicle valid now and at the horizon (parked ones too),
the straight-line distance from its current position to its position 3, 5 and 8 s later, median per bin of its
current speed (AV2 scenes hold 6 s of future: 3 s and 5 s only). Real: every scene of the four real sets
(densetnt.realdata). Writes realism.md (tables), realism.json (the same numbers), realism.png (histograms) and
travel.png (median travel per speed bin and horizon).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from densetnt.realdata import real_data_location
from densetnt.synth import SynthConfig, generate_scene
from densetnt_rt.scene import PREDICTED_TYPES, Scene

ROOT = Path(__file__).resolve().parents[1]
HALF_WINDOW = 2  # steps each side for finite differences (0.2 s at 10 Hz)
CHECKED = ("speed_mps", "accel_mps2", "yaw_rate_radps", "lane_offset_m")
TYPES = PREDICTED_TYPES
REAL_SOURCES = {"waymo": ("waymo",), "waymo_gd": ("waymo_gd_tune", "waymo_gd_report"), "av2": ("av2",)}
SPEED_BINS_MPS = (0.0, 1.0, 5.0, 10.0, np.inf)  # current-speed bins of the travel table: [lo, hi)
TRAVEL_HORIZONS_S = (3.0, 5.0, 8.0)
TRAVEL_TOLERANCE = 0.15  # synthetic median within 15 % of the real one
TRAVEL_MIN_TRACKS = 10  # judged only where both sides have this many tracks


def real_scenes(data: Path) -> dict[str, list[Scene]]:
    """Every real scene by source ("waymo": the fixtures, "waymo_gd": both GPUDrive halves, "av2"), read with
    densetnt.realdata's named sets; empty lists when the data or the readers are unavailable."""
    try:
        from densetnt.realdata import read_real_set

        return {src: [s for name in sets for s in read_real_set(name, data)] for src, sets in REAL_SOURCES.items()}
    except ImportError as e:  # readers not installed
        print(f"readers unavailable ({e}); synthetic statistics only", file=sys.stderr)
        return {src: [] for src in REAL_SOURCES}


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
    segs = [
        (lane.centerline[:-1], lane.centerline[1:])
        for lane in scene.map.lanes
        if lane.type in ("vehicle", "bus") and len(lane.centerline) > 1
    ]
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
    head = (
        "| statistic | type | synthetic p10 / p50 / p90 | "
        + " | ".join(f"{n} p10 / p50 / p90" for n in real)
        + " | real (pooled) | inside pooled 10-90 | inside per-source 10-90 envelope |"
    )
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

    panels = [
        ("speed_mps", "vehicle", (0, 25)),
        ("accel_mps2", "vehicle", (-5, 5)),
        ("yaw_rate_radps", "vehicle", (-0.8, 0.8)),
        ("lane_offset_m", "vehicle", (0, 3)),
        ("heading_error_rad", "vehicle", (0, 0.4)),
        ("speed_mps", "pedestrian", (0, 3)),
        ("accel_mps2", "pedestrian", (-2, 2)),
        ("yaw_rate_radps", "pedestrian", (-2, 2)),
        ("lane_length_m", "map", (0, 120)),
    ]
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


def vehicle_travel(scenes: list[Scene]) -> tuple[dict[tuple[int, float], list[float]], np.ndarray]:
    """Straight-line travel of every vehicle track valid at the current step and at each horizon step.

    Returns ({(bin, horizon_s): travel_m values}, now_per_bin (B,) int: vehicles valid at the current step
    per bin); bin b holds current speeds (m/s, from the track's velocity) in
    [SPEED_BINS_MPS[b], SPEED_BINS_MPS[b + 1]). A horizon past a scene's last step is skipped."""
    travel_m: dict[tuple[int, float], list[float]] = defaultdict(list)
    now_per_bin = np.zeros(len(SPEED_BINS_MPS) - 1, dtype=np.int64)
    for sc in scenes:
        c = sc.current_index
        for t in sc.tracks:
            if t.type != "vehicle" or not t.valid[c]:
                continue
            speed_mps = float(np.hypot(t.states[c, 3], t.states[c, 4]))
            b = int(np.searchsorted(SPEED_BINS_MPS, speed_mps, side="right")) - 1
            now_per_bin[b] += 1
            for h_s in TRAVEL_HORIZONS_S:
                end = c + int(round(h_s / sc.dt_s))
                if end < sc.num_steps and t.valid[end]:
                    travel_m[(b, h_s)].append(float(np.hypot(*(t.states[end, :2] - t.states[c, :2]))))
    return travel_m, now_per_bin


def travel_rows(real: list[Scene], synth: list[Scene]) -> list[dict]:
    """One row per speed bin and horizon: counts, medians (m), ratio and the 15 % check."""
    (rt, rn), (st, sn) = vehicle_travel(real), vehicle_travel(synth)
    rows = []
    for b in range(len(SPEED_BINS_MPS) - 1):
        lo, hi = SPEED_BINS_MPS[b], SPEED_BINS_MPS[b + 1]
        for h_s in TRAVEL_HORIZONS_S:
            r, s = rt.get((b, h_s), []), st.get((b, h_s), [])
            rm = float(np.median(r)) if r else None
            sm = float(np.median(s)) if s else None
            ratio = sm / rm if rm and sm is not None else None
            judged = len(r) >= TRAVEL_MIN_TRACKS and len(s) >= TRAVEL_MIN_TRACKS and ratio is not None
            rows.append(
                {
                    "bin": f"{lo:g}-{hi:g} m/s" if np.isfinite(hi) else f">= {lo:g} m/s",
                    "horizon_s": h_s,
                    "real_share": float(rn[b] / max(rn.sum(), 1)),
                    "synth_share": float(sn[b] / max(sn.sum(), 1)),
                    "real_n": len(r),
                    "real_median_m": rm,
                    "synth_n": len(s),
                    "synth_median_m": sm,
                    "ratio": ratio,
                    "within": (abs(ratio - 1.0) <= TRAVEL_TOLERANCE) if judged else None,
                }
            )
    return rows


def travel_table(rows: list[dict]) -> str:
    def f(x, fmt):
        return "-" if x is None else format(x, fmt)

    lines = [
        "| current speed | horizon | real share | synthetic share | real n | real median m | synthetic n | "
        "synthetic median m | ratio synthetic/real | within 15 % |",
        "|" + "---|" * 10,
    ]
    for r in rows:
        within = "" if r["within"] is None else ("yes" if r["within"] else "NO")
        if r["ratio"] is None and min(r["real_n"], r["synth_n"]) >= TRAVEL_MIN_TRACKS:
            within = "n/a (real median 0)"
        lines.append(
            f"| {r['bin']} | {r['horizon_s']:g} s | {r['real_share']:.2f} | {r['synth_share']:.2f} | "
            f"{r['real_n']} | {f(r['real_median_m'], '.1f')} | {r['synth_n']} | "
            f"{f(r['synth_median_m'], '.1f')} | {f(r['ratio'], '.2f')} | {within} |"
        )
    return "\n".join(lines)


def travel_plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bins = list(dict.fromkeys(r["bin"] for r in rows))
    fig, axes = plt.subplots(1, len(bins), figsize=(4 * len(bins), 3.8))
    for ax, name in zip(np.atleast_1d(axes), bins):
        mine = [r for r in rows if r["bin"] == name]
        x = np.arange(len(mine))
        for dx, key, n, label, color in (
            (-0.2, "real_median_m", "real_n", "real", "tab:orange"),
            (0.2, "synth_median_m", "synth_n", "synthetic", "tab:blue"),
        ):
            ax.bar(x + dx, [r[key] or 0.0 for r in mine], 0.4, label=label, color=color)
            for xi, r in zip(x, mine):
                ax.annotate(
                    f"n={r[n]}",
                    (xi + dx, r[key] or 0.0),
                    xytext=(0, 2),
                    textcoords="offset points",
                    ha="center",
                    fontsize=6,
                )
        ax.set_xticks(x, [f"{r['horizon_s']:g} s" for r in mine])
        ax.set_title(f"vehicles now at {name}", fontsize=9)
        ax.set_ylabel("median travel (m)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=200, help="number of synthetic scenes")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--data", type=Path, default=real_data_location())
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
    all_real = [s for sc in real.values() for s in sc]
    pooled = collect(all_real)
    text = table(synth, per_source, pooled)
    rows = travel_rows(all_real, synth_scenes)
    counts = ", ".join(f"{name}: {len(sc)}" for name, sc in real.items())
    header = (
        f"# Realism: synthetic vs real scenes\n\nsynthetic: {args.n} scenes (seed {args.seed}, "
        f"{rate:.1f} scenes/s generated on one core); real: {counts}\n\n"
    )
    travel_text = (
        "## Vehicle travel by current speed\n\nMedian straight-line distance (m) from the current "
        "position to the position at the horizon, every vehicle track valid at both steps (parked ones "
        "too); share: of the vehicles valid now, the share in each bin. Judged where both sides have >= "
        f"{TRAVEL_MIN_TRACKS} tracks and the real median is not 0 (most real vehicles below 1 m/s are "
        "parked, their recorded positions constant, so no ratio exists there).\n\n" + travel_table(rows)
    )
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "realism.md").write_text(header + text + "\n\n" + travel_text + "\n")
    report = {
        "synthetic": {"scenes": args.n, "seed": args.seed},
        "real": {n: len(sc) for n, sc in real.items()},
        "quantiles": _quantile_rows(synth, per_source, pooled),
        "travel": rows,
    }
    (args.out / "realism.json").write_text(json.dumps(report, indent=1) + "\n")
    histograms(synth, pooled, args.out / "realism.png")
    travel_plot(rows, args.out / "travel.png")
    if args.scenes_png:
        from densetnt.synth.scene.preview import save_grid

        save_grid(synth_scenes[:6], args.out / "scenes.png")
    print(header + text + "\n\n" + travel_text)
    return 0


def _quantile_rows(synth: dict, per_source: dict[str, dict], pooled: dict) -> list[dict]:
    """The quantile table's numbers: p10 / p50 / p90 (or the mean of a share) per statistic and side."""
    out = []
    for key in sorted(set(synth) | set(pooled), key=lambda k: (k[1], k[0])):
        sides = {"synthetic": synth, **per_source, "real": pooled}
        share = key[0].startswith("turn_share") or key[0] in ("off_lane_share", "junction_lane_share")
        out.append(
            {
                "statistic": key[0],
                "type": key[1],
                **{
                    name: (float(np.mean(d[key])) if d.get(key) else None) if share else quantiles(d.get(key, []))
                    for name, d in sides.items()
                },
            }
        )
    return out


if __name__ == "__main__":
    raise SystemExit(main())
