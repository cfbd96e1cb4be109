"""Scoring predictions against recorded futures: predict a scene's targets and add their metrics, for any
predictor (the onnxruntime :class:`~densetnt_rt.predictor.Predictor`, the training package's torch-backed one,
kinematic baselines). Training validation, ``densetnt eval``, export checks and the benchmarks all score here.

- Waymo metrics (minADE over the challenge's 2 Hz points, minFDE, miss rate, mAP at every horizon inside the
  future) per agent type: :func:`evaluate_predictor`.
- The Argoverse 2 single-agent benchmark (focal track, 6 s, K = 6): :func:`evaluate_av2`.
- A stream's predictions scored as deployed (each scene's earlier steps streamed first): :class:`StreamReplay`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

import numpy as np

from densetnt_rt.errors import InputError
from densetnt_rt.metrics import MetricAccumulator, argoverse_metrics, classify_trajectory, evaluate_waymo_sample
from densetnt_rt.metrics.waymo_miss import WAYMO_MISS_THRESHOLDS, MissThreshold, horizon_step
from densetnt_rt.pipeline.map_stream import KEEP_FRAMES
from densetnt_rt.predictor import Predictor, StreamingPredictor, TargetPrediction, other_rate
from densetnt_rt.scene import Scene
from densetnt_rt.scene.frames import frames_at
from densetnt_rt.scene.model import HEADING, VALID, VX, VY


class StreamReplay:
    """A predictor that predicts each scene's current frame the way a tracker's stream would: a fresh
    :class:`~densetnt_rt.predictor.StreamingPredictor` first sees the scene at its ``frames_before`` earlier
    steps (fewer when the recording starts later; each frame with the targets valid at its step), then the
    current one, whose predictions are returned. So what a stream keeps (map encodings and goal contexts of a
    ``map_context: map`` model) is scored, not only what a cold frame computes."""

    def __init__(self, predictor: Predictor, frames_before: int, keep_frames: int = KEEP_FRAMES) -> None:
        if frames_before < 1:
            raise ValueError(f"frames_before must be >= 1, got {frames_before}")
        self.predictor, self.frames_before, self.keep_frames = predictor, frames_before, keep_frames

    def route(self, agent_type: str):
        """The model spec ``agent_type`` is predicted with (:meth:`Predictor.route`)."""
        return self.predictor.route(agent_type)

    def predict(self, scene: Scene, name: str = "<scene>") -> list[TargetPrediction]:
        stream = StreamingPredictor(self.predictor, self.keep_frames)
        earlier = range(max(0, scene.current_index - self.frames_before), scene.current_index)
        for frame in frames_at(scene, earlier):
            if frame.targets:
                stream.predict(frame, name)
        return stream.predict(scene, name)


def scored_targets(scene: Scene, agent_type: str) -> list[str]:
    """The scene's targets of ``agent_type`` with at least one valid future step."""
    c = scene.current_index
    out = []
    for tid in scene.targets:
        track = scene.track(tid)
        if track.type == agent_type and track.states[c + 1 :, VALID].max(initial=0.0) > 0.5:
            out.append(tid)
    return out


WAYMO_ADE_HZ = 2.0  # the Waymo challenge scores trajectories at 2 Hz (16 points over 8 s)


def ade_stride(dt_s: float) -> int:
    """Steps between the points minADE averages over: 5 at 10 Hz (the challenge's 2 Hz), else every step."""
    stride = round(1.0 / (WAYMO_ADE_HZ * dt_s))
    return stride if stride >= 1 and abs(stride * dt_s * WAYMO_ADE_HZ - 1.0) < 1e-6 else 1


def thresholds_within(future_steps: int, dt_s: float) -> tuple[MissThreshold, ...]:
    """The Waymo horizons whose step lies inside the T predicted steps."""
    return tuple(th for th in WAYMO_MISS_THRESHOLDS if horizon_step(th.horizon_s, dt_s) < future_steps)


def ground_truth(scene: Scene, tid: str, steps: int):
    """(T, 2) world positions, (T,) valid, (T,) headings, (T,) speeds; missing steps invalid."""
    c = scene.current_index
    s = scene.track(tid).states[c + 1 : c + 1 + steps]
    pad = np.zeros((steps, s.shape[1]))
    pad[: len(s)] = s
    valid = pad[:, VALID] > 0.5
    return pad[:, :2], valid, pad[:, HEADING], np.hypot(pad[:, VX], pad[:, VY])


def add_scene(
    acc: MetricAccumulator, predictor: Predictor, scene: Scene, agent_type: str, steps: int, dt_s: float
) -> int:
    """Predict the scene's targets of ``agent_type`` and add their metrics; returns how many were added."""
    tids = scored_targets(scene, agent_type)
    if not tids:
        return 0
    thresholds = thresholds_within(steps, dt_s)
    now = scene.current_index
    for pred in predictor.predict(replace(scene, targets=tuple(tids))):
        gt, valid, heading, speed = ground_truth(scene, pred.track_id, steps)
        cur = scene.track(pred.track_id).states[now]
        cur_speed = float(np.hypot(cur[VX], cur[VY]))
        traj = pred.trajectories[:, :steps]
        result = evaluate_waymo_sample(
            traj,
            pred.probabilities,
            gt,
            valid,
            heading,
            cur_speed,
            thresholds=thresholds,
            dt_s=dt_s,
            stride=ade_stride(dt_s),
        )
        kind = classify_trajectory(cur[:2], float(cur[HEADING]), cur_speed, gt, valid, heading, speed)
        acc.add_waymo(agent_type, result, pred.probabilities, kind)
    return len(tids)


def score_scene(
    acc: MetricAccumulator, predictor, scene: Scene, agent_types: Iterable[str], steps: int | None = None
) -> dict[str, int]:
    """Add the metrics of every target of ``agent_types`` in ``scene``; the number added per type."""
    counts = {}
    for agent in agent_types:
        n = steps if steps is not None else predictor.route(agent).future_steps
        if hasattr(predictor, "route"):
            _check_scored_rate(scene, predictor.route(agent).dt_s)
        counts[agent] = add_scene(acc, predictor, scene, agent, n, scene.dt_s)
    return counts


def _check_scored_rate(scene: Scene, model_dt_s: float) -> None:
    """Metrics compare the predicted steps with the recorded ones, so the scene must be at the model's rate (a
    scene at another rate is predicted after resampling, at the model's rate, which its future is not)."""
    if other_rate(scene, model_dt_s):
        raise InputError(
            scene.scenario_id,
            "dt_s",
            f"{scene.dt_s} s between states: scoring needs the model's {model_dt_s} s (its predictions' step)",
        )


def evaluate_predictor(
    predictor, scenes: Iterable[Scene], agent_types: Iterable[str], steps: int | None = None, overall: str = "types"
) -> tuple[dict[str, dict[str, float]], dict[str, int]]:
    """Metrics per agent type plus ``"all"`` (``overall="types"``: the mean over types; ``"samples"``: pooled
    over targets) and the number of targets per type. ``predictor``: a :class:`Predictor` (each type scored over
    the horizon of the model it is routed to) or anything with ``predict(scene)`` given ``steps`` (e.g. a
    kinematic baseline)."""
    types = list(agent_types)
    acc = MetricAccumulator()
    counts = dict.fromkeys(types, 0)
    for scene in scenes:
        for agent, n in score_scene(acc, predictor, scene, types, steps).items():
            counts[agent] += n
    return acc.compute(overall=overall), counts


AV2_STEPS = 60  # Argoverse 2: 6 s at 10 Hz


def av2_row(predictor, scene: Scene) -> tuple[float, float, float, float] | None:
    """(minADE, minFDE, miss at 2 m, brier-minFDE) of the scene's focal track (``targets[0]``), K = 6; None when
    its 6 s future is not fully valid."""
    focal = scene.targets[0]
    gt, valid, _, _ = ground_truth(scene, focal, AV2_STEPS)
    if not valid.all():
        return None
    (pred,) = predictor.predict(replace(scene, targets=(focal,)))
    r = argoverse_metrics(pred.trajectories[:, :AV2_STEPS], pred.probabilities, gt, k=6)
    return (r.min_ade, r.min_fde, r.miss, r.brier_min_fde)


def av2_summary(rows: list[tuple[float, float, float, float]]) -> dict[str, float]:
    """The means of :func:`av2_row` rows ({} for none)."""
    if not rows:
        return {}
    m = np.mean(rows, axis=0)
    return {"minADE": m[0], "minFDE": m[1], "MR@2m": m[2], "brier-minFDE": m[3]}


def evaluate_av2(predictor, scenes: Iterable[Scene]) -> tuple[dict[str, float], int]:
    """The Argoverse 2 single-agent benchmark on Argoverse scenes: the focal track (``targets[0]``) of each scene
    with a full 6 s future, K = 6: mean minADE, minFDE, miss rate at 2 m and brier-minFDE, and the count."""
    rows = [r for r in (av2_row(predictor, s) for s in scenes) if r is not None]
    return av2_summary(rows), len(rows)
