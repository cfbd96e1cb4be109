"""Kinematic baselines with the Predictor interface: constant velocity (K = 1) and a K-mode fan of constant
speed-and-yaw-rate rollouts. Evaluation scores them with the same code as the model."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt_rt.predictor import TargetPrediction
from densetnt_rt.scene import Scene
from densetnt_rt.scene.model import HEADING, VALID, VX, VY

# (speed scale, yaw rate rad/s) of the six fan modes, with their prior probabilities
FAN_MODES = ((1.0, 0.0), (0.6, 0.0), (1.25, 0.0), (1.0, 0.12), (1.0, -0.12), (0.0, 0.0))
FAN_PRIOR = (0.4, 0.15, 0.1, 0.12, 0.12, 0.11)


def rollout(
    xy: np.ndarray,
    heading_rad: float,
    speed_mps: float,
    yaw_rate: np.ndarray,
    speed_scale: np.ndarray,
    steps: int,
    dt_s: float,
) -> np.ndarray:
    """(K, T, 2) positions of K constant speed/yaw-rate motions from ``xy`` ((2,)), steps 1..T."""
    t = np.arange(1, steps + 1) * dt_s
    yaw = heading_rad + yaw_rate[:, None] * t[None]  # (K, T)
    step = (speed_scale * speed_mps)[:, None] * dt_s
    dx = np.cumsum(step * np.cos(yaw), axis=1)
    dy = np.cumsum(step * np.sin(yaw), axis=1)
    return np.stack([xy[0] + dx, xy[1] + dy], -1)


def motion_now(scene: Scene, track_id: str) -> tuple[np.ndarray, float, float]:
    """Current position (2,), heading of motion (rad) and speed (m/s) from the observed states."""
    st = scene.track(track_id).states[: scene.current_index + 1]
    now = st[-1]
    speed = float(np.hypot(now[VX], now[VY]))
    heading = float(np.arctan2(now[VY], now[VX])) if speed > 0.5 else float(now[HEADING])
    valid = st[st[:, VALID] > 0.5]
    if speed == 0.0 and len(valid) >= 2:  # no velocity in the data: finite difference of positions
        d = valid[-1, :2] - valid[-2, :2]
        speed = float(np.linalg.norm(d) / scene.dt_s)
    return now[:2].copy(), heading, speed


@dataclass
class BaselinePredictor:
    """``kind`` is "constant_velocity" or "cv_fan"; predicts ``steps`` future steps for every target."""

    kind: str
    steps: int = 80

    def predict(self, scene: Scene, name: str = "<scene>") -> list[TargetPrediction]:
        out = []
        for tid in scene.targets:
            xy, heading, speed = motion_now(scene, tid)
            if self.kind == "constant_velocity":
                scale, yaw, prior = np.array([1.0]), np.array([0.0]), np.array([1.0])
            else:
                scale = np.array([m[0] for m in FAN_MODES])
                yaw = np.array([m[1] for m in FAN_MODES])
                prior = np.array(FAN_PRIOR)
            traj = rollout(xy, heading, speed, yaw, scale, self.steps, scene.dt_s)
            out.append(
                TargetPrediction(
                    track_id=tid,
                    agent_type=scene.track(tid).type,
                    model=self.kind,
                    probabilities=prior / prior.sum(),
                    trajectories=traj,
                    goals=traj[:, [min(29, self.steps - 1), min(49, self.steps - 1), -1]],
                    candidates=np.zeros((0, 2)),
                    heatmap=np.zeros(0),
                    fallback=False,
                )
            )
        return out
