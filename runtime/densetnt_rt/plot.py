"""Figure-3-style pictures: map in grey, dense goal probabilities in red, selected goals and trajectories in
orange with their probabilities, ground truth in green when the scene has it. Needs matplotlib
(``pip install 'densetnt-rt[plot]'``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from densetnt_rt.atomic import atomic_open
from densetnt_rt.errors import DenseTNTError
from densetnt_rt.predictor import TargetPrediction
from densetnt_rt.scene import Scene


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise DenseTNTError("--plot needs matplotlib: pip install 'densetnt-rt[plot]'") from None
    return plt


def plot_target(scene: Scene, pred: TargetPrediction, path: Path, view_m: float = 60.0) -> None:
    """Write one PNG for ``pred``, framing its history, predictions and ground truth (at least ``view_m`` wide)."""
    plt = _pyplot()
    track = scene.track(pred.track_id)
    c = scene.current_index
    now = track.states[c, :2]
    fig, ax = plt.subplots(figsize=(7, 7), dpi=110)
    for lane in scene.map.lanes:
        ax.plot(lane.centerline[:, 0], lane.centerline[:, 1], color="0.78", lw=0.8, zorder=1)
    for edge in scene.map.road_edges:
        ax.plot(edge.points[:, 0], edge.points[:, 1], color="0.45", lw=1.0, zorder=1)
    for cw in scene.map.crosswalks:
        ring = np.vstack([cw.points, cw.points[:1]])
        ax.plot(ring[:, 0], ring[:, 1], color="0.6", lw=0.8, ls="--", zorder=1)
    for t in scene.tracks:
        h = t.states[: c + 1][t.valid[: c + 1]]
        if len(h) and t.id != pred.track_id:
            ax.plot(h[:, 0], h[:, 1], color="tab:blue", lw=1.0, alpha=0.5, zorder=2)
            ax.scatter(h[-1, 0], h[-1, 1], s=10, color="tab:blue", alpha=0.6, zorder=2)
    heat = np.sqrt(pred.heatmap / max(pred.heatmap.max(), 1e-12))  # sqrt: the tails of the distribution show
    shown = heat > 0.03
    ax.scatter(
        pred.candidates[shown, 0],
        pred.candidates[shown, 1],
        c=heat[shown],
        cmap="Reds",
        vmin=0,
        vmax=1,
        s=9,
        marker="s",
        linewidths=0,
        zorder=3,
    )
    hist = track.states[: c + 1][track.valid[: c + 1]]
    ax.plot(hist[:, 0], hist[:, 1], color="k", lw=2.0, zorder=5)
    if scene.has_future:
        fut = track.states[c + 1 :][track.valid[c + 1 :]]
        ax.plot(fut[:, 0], fut[:, 1], color="tab:green", lw=2.2, zorder=6, label="ground truth")
    for k, (prob, traj, goals) in enumerate(zip(pred.probabilities, pred.trajectories, pred.goals)):
        ax.plot(
            np.r_[now[0], traj[:, 0]],
            np.r_[now[1], traj[:, 1]],
            color="darkorange",
            lw=1.6,
            zorder=7,
            label="prediction" if k == 0 else None,
        )
        ax.scatter(goals[:, 0], goals[:, 1], s=[14, 20, 34], color="darkorange", edgecolor="k", lw=0.5, zorder=8)
        ax.annotate(f"{prob:.2f}", goals[2], xytext=(4, 4), textcoords="offset points", fontsize=8, zorder=9)
    parts = [now[None], pred.trajectories.reshape(-1, 2)]
    if scene.has_future:
        parts.append(track.states[c + 1 :][track.valid[c + 1 :], :2])
    pts = np.concatenate(parts)
    lo, hi = pts.min(0), pts.max(0)
    centre, half = (lo + hi) / 2, max(view_m / 2, (hi - lo).max() / 2 + 12.0)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal")
    ax.set_title(
        f"{scene.scenario_id}  track {pred.track_id} ({pred.agent_type})"
        + ("  [fallback goals]" if pred.fallback else ""),
        fontsize=9,
    )
    ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    fig.tight_layout()
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png")
    plt.close(fig)
