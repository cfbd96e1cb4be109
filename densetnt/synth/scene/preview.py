"""Matplotlib pictures of scenes: map, agent histories (solid) and futures (faint), targets highlighted."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from densetnt_rt.scene import Scene

COLORS = {"vehicle": "tab:blue", "pedestrian": "tab:red", "cyclist": "tab:green", "other": "tab:gray"}
SIGNAL_COLORS = {
    "stop": "red",
    "arrow_stop": "red",
    "caution": "orange",
    "arrow_caution": "orange",
    "go": "green",
    "arrow_go": "green",
}


def draw_scene(ax, scene: Scene, radius_m: float | None = 70.0) -> None:
    """Draw ``scene`` on a matplotlib axis, centred on the SDC's current position when there is one."""
    m = scene.map
    for poly in m.driveways:
        ax.fill(*poly.points.T, color="#e8e0c8", zorder=0)
    for poly in m.crosswalks:
        ax.fill(*poly.points.T, color="#d0d0ff", zorder=1)
    for e in m.road_edges:
        ax.plot(*e.points.T, color="black", lw=0.9, zorder=2)
    for line in m.road_lines:
        color = "goldenrod" if "yellow" in line.type else "#999999"
        ax.plot(*line.points.T, color=color, lw=0.6, ls="--" if "broken" in line.type else "-", zorder=2)
    for lane in m.lanes:
        style = dict(color="#66aa66" if lane.type == "bike" else ("#c08080" if lane.is_intersection else "#8080c0"))
        ax.plot(*lane.centerline.T, lw=0.5, alpha=0.7, zorder=3, **style)
    lanes = {lane.id: lane for lane in m.lanes}
    for sig in scene.signals:
        p = sig.stop_point if sig.stop_point is not None else lanes[sig.lane].centerline[0]
        ax.plot(p[0], p[1], "s", ms=3, color=SIGNAL_COLORS.get(sig.state, "gray"), zorder=6)
    for s in m.stop_signs:
        ax.plot(s.position[0], s.position[1], "8", ms=5, color="darkred", zorder=6)
    c = scene.current_index
    for t in scene.tracks:
        _draw_track(ax, t, c, t.id in scene.targets, t.id == scene.sdc)
    if radius_m is not None:
        center = _center(scene)
        ax.set_xlim(center[0] - radius_m, center[0] + radius_m)
        ax.set_ylim(center[1] - radius_m, center[1] + radius_m)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(scene.scenario_id, fontsize=7)


def _draw_track(ax, track, c: int, is_target: bool, is_sdc: bool) -> None:
    valid = track.valid
    xy = track.states[:, :2]
    color = "black" if is_sdc else COLORS.get(track.type, "gray")
    past = valid.copy()
    past[c + 1 :] = False
    fut = valid.copy()
    fut[: c + 1] = False
    lw = 1.6 if is_target else 0.8
    if fut.any():
        ax.plot(*xy[fut].T, color=color, lw=lw * 0.8, alpha=0.35 if not is_target else 0.8, zorder=4)
    if past.any():
        ax.plot(*xy[past].T, color=color, lw=lw, zorder=5)
    if valid[c]:
        x, y, h = track.states[c, 0], track.states[c, 1], track.states[c, 2]
        _box(ax, x, y, h, track.length_m, track.width_m, color, is_target)


def _box(ax, x, y, h, length, width, color, is_target) -> None:
    u = np.array([np.cos(h), np.sin(h)])
    n = np.array([-u[1], u[0]])
    corners = np.array(
        [
            u * length / 2 + n * width / 2,
            -u * length / 2 + n * width / 2,
            -u * length / 2 - n * width / 2,
            u * length / 2 - n * width / 2,
        ]
    ) + [x, y]
    ax.fill(
        *corners.T,
        color=color,
        alpha=0.9 if is_target else 0.55,
        zorder=6,
        ec="magenta" if is_target else None,
        lw=1.2 if is_target else 0,
    )


def _center(scene: Scene) -> np.ndarray:
    c = scene.current_index
    if scene.sdc is not None:
        return scene.track(scene.sdc).states[c, :2]
    valid = [t.states[c, :2] for t in scene.tracks if t.valid[c]]
    return np.mean(valid, axis=0) if valid else np.zeros(2)


def save_grid(scenes: Sequence[Scene], path: str | Path, cols: int = 3, radius_m: float = 70.0) -> Path:
    """A PNG with one panel per scene."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = int(np.ceil(len(scenes) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 5 * rows), squeeze=False)
    for ax, scene in zip(axes.ravel(), scenes):
        draw_scene(ax, scene, radius_m)
    for ax in axes.ravel()[len(scenes) :]:
        ax.axis("off")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
