"""Scene -> training samples with the runtime's vectoriser and goal sampler (one implementation everywhere).

A scene's samples are one flat mapping of arrays, the layout of the cache's ``.npz`` files, with one set of
members per target b (so reading one sample decompresses only its own arrays): ``vectors_b`` (P_b, V, F)
float32, ``vector_mask_b`` (P_b, V) bool, ``poses_b`` (P_b, 4) float32 (every polyline's x, y, cos, sin in the
target frame), ``goals_b`` (G_b, 2) float32, ``future_b`` (T, 2) float32 in the
target's frame, ``future_valid_b`` (T,) bool; with a ``lane_route`` vectoriser also ``routes_b`` (P_b, R)
float32 (:mod:`densetnt_rt.vectorise.lane_route`); plus ``target_ids`` (B,) str and ``scene_id`` () str.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from densetnt.model.config import ModelConfig
from densetnt.train.augment import augment_scene
from densetnt.train.config import DataConfig
from densetnt_rt.evaluation import scored_targets
from densetnt_rt.goals import sample_goals
from densetnt_rt.scene import Scene
from densetnt_rt.scene.model import VALID
from densetnt_rt.vectorise import prepare_scene, vectorise_targets
from densetnt_rt.vectorise.frame import TargetFrame


@dataclass(frozen=True)
class Sample:
    """One target. vectors (P, V, F) float32, vector_mask (P, V) bool, poses (P, 4) float32, goals (G, 2) float32,
    future (T, 2) float32 and future_valid (T,) bool in the target frame, true_goals (S, 2) float32 (gaps filled
    from the nearest valid step), true_goal_valid (S,) bool (the horizon step itself is valid); routes (P, R)
    float32 the polylines' lane route features (a ``lane_route`` vectoriser's), else None."""

    vectors: np.ndarray
    vector_mask: np.ndarray
    poses: np.ndarray
    goals: np.ndarray
    future: np.ndarray
    future_valid: np.ndarray
    true_goals: np.ndarray
    true_goal_valid: np.ndarray
    scene_id: str = ""
    target_id: str = ""
    routes: np.ndarray | None = None


def training_targets(scene: Scene, agent_type: str) -> list[str]:
    """The scene's targets of ``agent_type`` with at least one valid future step (those the evaluation scores)."""
    return scored_targets(scene, agent_type)


def target_future(scene: Scene, target_id: str, frame: TargetFrame, future_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """(T, 2) float32 future positions in the target frame and (T,) bool validity; missing steps are invalid."""
    c = scene.current_index
    states = scene.track(target_id).states[c + 1 : c + 1 + future_steps]
    xy = np.zeros((future_steps, 2), dtype=np.float32)
    valid = np.zeros(future_steps, dtype=bool)
    n = len(states)
    valid[:n] = states[:, VALID] > 0.5
    xy[:n] = frame.to_local(states[:, :2])
    xy[~valid] = 0.0
    return xy, valid


def horizon_goals(future: np.ndarray, valid: np.ndarray, steps: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """True positions at the horizon steps: (S, 2) float32 (an invalid step takes the nearest valid step's
    position, zeros if none) and (S,) bool validity of the step itself."""
    idx = np.flatnonzero(valid)
    goals = np.zeros((len(steps), 2), dtype=np.float32)
    ok = np.array([bool(valid[s]) for s in steps])
    if len(idx):
        nearest = idx[np.abs(idx[None, :] - np.array(steps)[:, None]).argmin(axis=1)]
        goals[:] = future[nearest]
    return goals, ok


def scene_samples(scene: Scene, data: DataConfig, model: ModelConfig) -> dict[str, np.ndarray]:
    """Every training target of ``scene`` in the layout of the module docstring."""
    if abs(scene.dt_s - model.dt_s) > 1e-6:
        raise ValueError(f"scene {scene.scenario_id}: dt_s {scene.dt_s} differs from the model's {model.dt_s}")
    tids = training_targets(scene, data.agent_type)
    out = {"target_ids": np.array(tids, dtype=np.str_), "scene_id": np.array(scene.scenario_id, dtype=np.str_)}
    if not tids:
        return out
    scene = augment_scene(scene, data.augment, tids)
    prepared = prepare_scene(scene.observed(), data.vectoriser)
    vb = vectorise_targets(prepared, tids)
    gb = sample_goals(prepared, tids, data.goals)
    for b, tid in enumerate(tids):
        row = vb.row(b)
        future, valid = target_future(scene, tid, vb.frames[b], model.future_steps)
        out |= {
            f"vectors_{b}": row.vectors[0],
            f"vector_mask_{b}": row.vector_mask[0],
            f"poses_{b}": row.poses[0],
            f"goals_{b}": gb.row(b),
            f"future_{b}": future,
            f"future_valid_{b}": valid,
        }
        if row.routes is not None:
            out[f"routes_{b}"] = row.routes[0]
    return out


def num_samples(arrays: Mapping[str, np.ndarray]) -> int:
    return int(len(arrays["target_ids"]))


def sample_at(arrays: Mapping[str, np.ndarray], b: int, model: ModelConfig) -> Sample:
    """Target ``b`` of a scene's arrays (a dict, or an open lazy ``np.load`` of a cache file)."""
    future, valid = arrays[f"future_{b}"], arrays[f"future_valid_{b}"]
    goals, goal_valid = horizon_goals(future, valid, model.horizon_steps)
    return Sample(
        vectors=arrays[f"vectors_{b}"],
        vector_mask=arrays[f"vector_mask_{b}"],
        poses=arrays[f"poses_{b}"],
        goals=arrays[f"goals_{b}"],
        future=future,
        future_valid=valid,
        true_goals=goals,
        true_goal_valid=goal_valid,
        scene_id=str(arrays["scene_id"]),
        target_id=str(arrays["target_ids"][b]),
        routes=arrays[f"routes_{b}"] if f"routes_{b}" in arrays else None,
    )


NEAR_GOALS = 48  # hard negatives kept around each true goal when subsampling


def subsample_goals(sample: Sample, max_goals: int, seed: int) -> Sample:
    """At most ``max_goals`` candidates for training: per horizon the candidate nearest the true goal (the label,
    so labels are the same as with every candidate) and its ``NEAR_GOALS`` nearest neighbours, then a random
    rest drawn with ``seed`` (fixed per sample, so resumed runs see the same candidates)."""
    g = sample.goals
    if max_goals <= 0 or len(g) <= max_goals:
        return sample
    d = np.linalg.norm(g[None, :, :] - sample.true_goals[:, None, :], axis=-1)  # (S, G)
    near = np.argsort(d, axis=1, kind="stable")[:, : NEAR_GOALS + 1].ravel()
    keep = np.zeros(len(g), dtype=bool)
    keep[near] = True
    rest = np.flatnonzero(~keep)
    n_rest = max(0, max_goals - int(keep.sum()))
    keep[np.random.default_rng(seed).choice(rest, size=min(n_rest, len(rest)), replace=False)] = True
    return dataclasses.replace(sample, goals=g[keep])
