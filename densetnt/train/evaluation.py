"""Evaluation of a torch model with the deployed path: the runtime's Predictor (vectoriser, goal sampler,
three-stage decoding) on the :class:`~densetnt.model.torch_backend.TorchBackend`, scored by the runtime's
Waymo metrics (minADE, minFDE, miss rate, mAP at every horizon inside the future)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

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
                     c.future_steps, {"backend": "torch"})
    return Predictor({data.agent_type: spec})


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
                                       thresholds=thresholds, dt_s=dt_s)
        kind = classify_trajectory(cur[:2], float(cur[HEADING]), cur_speed, gt, valid, heading, speed)
        acc.add_waymo(agent_type, result, pred.probabilities, kind)
    return len(tids)


def evaluate_scenes(model: DenseTNT, scenes: Iterable[Scene], data: DataConfig, decode: DecodeConfig,
                    device: str | torch.device = "cpu") -> tuple[dict[str, float], int]:
    """Metrics row of ``data.agent_type`` (``{"minADE@3s": ..., "minADE": ..., "mAP": ...}``) and the number of
    targets evaluated."""
    predictor = torch_predictor(model, data, decode, device)
    acc = MetricAccumulator()
    n = 0
    for scene in scenes:
        n += add_scene(acc, predictor, scene, data.agent_type, model.config.future_steps, model.config.dt_s)
    table = acc.compute()
    return table.get(data.agent_type, {}), n
