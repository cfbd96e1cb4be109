"""Evaluation of a torch model with the deployed path: the runtime's Predictor (vectoriser, goal sampler,
three-stage decoding) on the :class:`~densetnt.model.torch_backend.TorchBackend`, scored by the runtime's
Waymo metrics (minADE, minFDE, miss rate, mAP at every horizon inside the future)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from densetnt_rt.metrics import MetricAccumulator, classify_trajectory, evaluate_waymo_sample
from densetnt_rt.metrics.waymo_miss import WAYMO_MISS_THRESHOLDS, MissThreshold, horizon_step
from densetnt_rt.pipeline import DecodeConfig
from densetnt_rt.predictor import ModelSpec, Predictor
from densetnt_rt.scene import Scene
from densetnt_rt.scene.model import HEADING, VALID, VX, VY

from densetnt.model.densetnt import DenseTNT
from densetnt.model.torch_backend import TorchBackend
from densetnt.train.config import DataConfig
from densetnt.train.samples import training_targets


def torch_predictor(model: DenseTNT, data: DataConfig, decode: DecodeConfig, device: str | torch.device = "cpu"
                    ) -> Predictor:
    c = model.config
    spec = ModelSpec(data.agent_type, TorchBackend(model, device), data.vectoriser, data.goals, decode, c.dt_s,
                     c.future_steps, {"backend": "torch"}, c.horizons_s)
    return Predictor({data.agent_type: spec})


WAYMO_ADE_HZ = 2.0  # the Waymo challenge scores trajectories at 2 Hz (16 points over 8 s)


def ade_stride(dt_s: float) -> int:
    """Steps between the points minADE averages over: 5 at 10 Hz (the challenge's 2 Hz), else every step."""
    stride = round(1.0 / (WAYMO_ADE_HZ * dt_s))
    return stride if stride >= 1 and abs(stride * dt_s * WAYMO_ADE_HZ - 1.0) < 1e-6 else 1


def thresholds_within(future_steps: int, dt_s: float) -> tuple[MissThreshold, ...]:
    """The Waymo horizons whose step lies inside the T predicted steps."""
    return tuple(th for th in WAYMO_MISS_THRESHOLDS if horizon_step(th.horizon_s, dt_s) < future_steps)


def _ground_truth(scene: Scene, tid: str, steps: int):
    """(T, 2) world positions, (T,) valid, (T,) headings, (T,) speeds; missing steps invalid."""
    c = scene.current_index
    s = scene.track(tid).states[c + 1 : c + 1 + steps]
    pad = np.zeros((steps, s.shape[1]))
    pad[: len(s)] = s
    valid = pad[:, VALID] > 0.5
    return pad[:, :2], valid, pad[:, HEADING], np.hypot(pad[:, VX], pad[:, VY])


def add_scene(acc: MetricAccumulator, predictor: Predictor, scene: Scene, agent_type: str, steps: int,
              dt_s: float) -> int:
    """Predict the scene's targets of ``agent_type`` and add their metrics; returns how many were added."""
    tids = training_targets(scene, agent_type)
    if not tids:
        return 0
    thresholds = thresholds_within(steps, dt_s)
    now = scene.current_index
    for pred in predictor.predict(replace(scene, targets=tuple(tids))):
        gt, valid, heading, speed = _ground_truth(scene, pred.track_id, steps)
        cur = scene.track(pred.track_id).states[now]
        cur_speed = float(np.hypot(cur[VX], cur[VY]))
        traj = pred.trajectories[:, :steps]
        result = evaluate_waymo_sample(traj, pred.probabilities, gt, valid, heading, cur_speed,
                                       thresholds=thresholds, dt_s=dt_s, stride=ade_stride(dt_s))
        kind = classify_trajectory(cur[:2], float(cur[HEADING]), cur_speed, gt, valid, heading, speed)
        acc.add_waymo(agent_type, result, pred.probabilities, kind)
    return len(tids)


def evaluate_predictor(predictor, scenes: Iterable[Scene], agent_types: Iterable[str], steps: int | None = None,
                       overall: str = "types") -> tuple[dict[str, dict[str, float]], dict[str, int]]:
    """Metrics per agent type plus ``"all"`` (``overall="types"``: the mean over types; ``"samples"``: pooled
    over targets) and the number of targets per type. ``predictor``: a :class:`Predictor` (each type scored over
    the horizon of the model it is routed to) or anything with ``predict(scene)`` given ``steps`` (e.g. a
    kinematic baseline)."""
    types = list(agent_types)
    acc = MetricAccumulator()
    counts = dict.fromkeys(types, 0)
    for scene in scenes:
        for agent in types:
            n = steps if steps is not None else predictor.route(agent).future_steps
            counts[agent] += add_scene(acc, predictor, scene, agent, n, scene.dt_s)
    return acc.compute(overall=overall), counts


def evaluate_scenes(model: DenseTNT, scenes: Iterable[Scene], data: DataConfig, decode: DecodeConfig,
                    device: str | torch.device = "cpu") -> tuple[dict[str, float], int]:
    """Metrics row of ``data.agent_type`` (``{"minADE@3s": ..., "minADE": ..., "mAP": ...}``) and the number of
    targets evaluated."""
    table, counts = evaluate_predictor(torch_predictor(model, data, decode, device), scenes, [data.agent_type])
    return table.get(data.agent_type, {}), counts[data.agent_type]


def load_eval_predictor(path: str | Path, decode_overrides: list[str], device: str = "cpu", threads: int = 2
                        ) -> tuple[Predictor, str]:
    """(predictor, backend name) for a checkpoint file (torch) or a bundle / pack folder (onnxruntime), with
    DecodeConfig overrides (``["k=3", "nms_radius_m=[2,3,5]"]``) on top of the model's own decode config."""
    from densetnt.train.checkpoint import model_from_checkpoint
    from densetnt.train.config import apply_overrides
    from densetnt.train.typed import build

    if Path(path).is_file():
        torch.set_num_threads(threads)
        model, cfg = model_from_checkpoint(path)
        decode = build(DecodeConfig, apply_overrides(cfg.decode, decode_overrides), "decode")
        return torch_predictor(model, cfg.data, decode, device), "torch"
    predictor = Predictor.load(path, threads=threads)
    for t, spec in predictor.models.items():
        decode = build(DecodeConfig, apply_overrides(spec.decode.to_dict(), decode_overrides), "decode")
        predictor.models[t] = replace(spec, decode=decode)
    return predictor, "onnxruntime"


AV2_STEPS = 60  # Argoverse 2: 6 s at 10 Hz


def evaluate_av2(predictor, scenes: Iterable[Scene]) -> tuple[dict[str, float], int]:
    """The Argoverse 2 single-agent benchmark on Argoverse scenes: the focal track (``targets[0]``) of each scene
    with a full 6 s future, K = 6: mean minADE, minFDE, miss rate at 2 m and brier-minFDE, and the count."""
    from densetnt_rt.metrics import argoverse_metrics

    rows = []
    for scene in scenes:
        focal = scene.targets[0]
        gt, valid, _, _ = _ground_truth(scene, focal, AV2_STEPS)
        if not valid.all():
            continue
        (pred,) = predictor.predict(replace(scene, targets=(focal,)))
        r = argoverse_metrics(pred.trajectories[:, :AV2_STEPS], pred.probabilities, gt, k=6)
        rows.append((r.min_ade, r.min_fde, r.miss, r.brier_min_fde))
    if not rows:
        return {}, 0
    m = np.mean(rows, axis=0)
    return {"minADE": m[0], "minFDE": m[1], "MR@2m": m[2], "brier-minFDE": m[3]}, len(rows)
