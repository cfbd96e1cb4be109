"""Scene -> target-centric polylines: crop to the submap, rotate, emit vectors. One implementation, used by
training, evaluation, export checks, benchmarks and the runtime."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from densetnt_rt.scene.model import HEADING, VALID, VX, VY, Scene
from densetnt_rt.vectorise import features as F
from densetnt_rt.vectorise.batch import VectorBatch, stack_routes, stack_rows
from densetnt_rt.vectorise.config import VectoriserConfig
from densetnt_rt.vectorise.frame import TargetFrame
from densetnt_rt.vectorise.lane_route import NUM_ROUTE_FEATURES, lane_route_features
from densetnt_rt.vectorise.poses import pose_features, segment_poses, to_polyline_frames
from densetnt_rt.vectorise.prepared import PreparedScene, prepare_scene


def vectorise_scene(
    scene: Scene, config: VectoriserConfig, target_ids: Sequence[str] | None = None
) -> tuple[VectorBatch, PreparedScene]:
    """Vectorise several targets of one scene, sharing the scene-level work. Defaults to ``scene.targets``."""
    prepared = prepare_scene(scene, config, target_ids)
    return vectorise_targets(prepared, prepared.target_ids), prepared


def target_frame(prepared: PreparedScene, target_id: str) -> TargetFrame:
    if target_id not in prepared.target_ids:
        raise ValueError(f"{target_id!r} was not among the target_ids the scene was prepared for")
    i = prepared.agent_ids.index(target_id)
    now = prepared.hist[i, -1]
    if now[VALID] < 0.5:
        raise ValueError(f"target {target_id!r} has no valid state at the current step")
    extra_m = prepared.config.submap_extra_m(float(np.hypot(now[VX], now[VY])))
    return TargetFrame(origin=now[:2].copy(), heading_rad=float(now[HEADING]), submap_extra_m=extra_m)


def vectorise_targets(prepared: PreparedScene, target_ids: Sequence[str]) -> VectorBatch:
    """(B, P, V, F) polylines for each target (see :class:`VectorBatch`), in the target frame or, with
    ``config.frame == "polyline"``, each in its own frame."""
    rows, frames, n_agents, routes = [], [], [], []
    for tid in target_ids:
        frame = target_frame(prepared, tid)
        av, am, ap = _agent_vectors(prepared, frame, tid)
        local = frame.to_local(prepared.seg_points)  # (S, Q, 2)
        keep = kept_segments(prepared, frame, local)
        sv, sm, sp = segment_vectors(prepared, local[keep], keep)
        vectors, mask, poses = np.concatenate([av, sv]), np.concatenate([am, sm]), np.concatenate([ap, sp])
        if prepared.config.frame == "polyline":
            vectors = to_polyline_frames(vectors, mask, poses)
        rows.append((vectors, mask, pose_features(poses)))
        frames.append(frame)
        n_agents.append(len(av))
        if prepared.config.lane_route:
            routes.append(polyline_routes(prepared, frame, len(av), np.flatnonzero(keep)))
    vectors, vmask, pmask, poses = stack_rows(rows)
    return VectorBatch(
        vectors,
        vmask,
        pmask,
        np.array(n_agents, dtype=np.int64),
        tuple(frames),
        tuple(target_ids),
        poses,
        stack_routes(routes, vectors.shape[1]) if prepared.config.lane_route else None,
    )


def polyline_routes(prepared: PreparedScene, frame: TargetFrame, n_agents: int, segments: np.ndarray) -> np.ndarray:
    """(n_agents + S_b, R) float32 every polyline's lane route features (:mod:`~densetnt_rt.vectorise.lane_route`;
    zero for the agents), the map ``segments`` (S_b,) int64 after the agents."""
    agents = np.zeros((n_agents, NUM_ROUTE_FEATURES), dtype=np.float32)
    return np.concatenate([agents, lane_route_features(prepared, frame, segments)])


def in_submap(local: np.ndarray, config: VectoriserConfig, extra_m: float = 0.0) -> np.ndarray:
    """(..., 2) local points -> (...) bool, inside the submap: the circle, stretched ``extra_m`` forward into a
    capsule (``TargetFrame.submap_extra_m``)."""
    return submap_distance_m(local, config, extra_m) <= config.radius_m


def submap_distance_m(local: np.ndarray, config: VectoriserConfig, extra_m: float = 0.0) -> np.ndarray:
    """(..., 2) local points -> (...) float64 distance to the submap's axis (the circle's centre, or the
    capsule's centre segment from (0, center_ahead_m) to (0, center_ahead_m + extra_m))."""
    y = local[..., 1]
    dy = y - np.clip(y, config.center_ahead_m, config.center_ahead_m + extra_m)
    dx = local[..., 0]  # not a sum over a last axis of 2: slow
    return np.sqrt(dx * dx + dy * dy)


def _agent_vectors(prepared: PreparedScene, frame: TargetFrame, target_id: str):
    """(A_b, V, F) vectors, (A_b, V) mask and (A_b, 3) local poses (last position and heading) of the agents
    inside the submap, the target first."""
    out, mask, poses = all_agent_vectors(prepared, frame)
    ti = prepared.agent_ids.index(target_id)
    idx = kept_agents(prepared, frame, target_id, poses[:, :2])
    out = out[idx]
    out[0, mask[ti], F.IS_TARGET] = 1.0
    return out, mask[idx], poses[idx]


def kept_agents(prepared: PreparedScene, frame: TargetFrame, target_id: str, last_local: np.ndarray) -> np.ndarray:
    """(A_b,) int64 indices of the agents whose last observed position (``last_local`` (A, 2), ``frame``) is inside
    the target's submap, the target first."""
    valid = (prepared.hist[:, :, VALID] > 0.5).any(1)
    keep = valid & in_submap(last_local, prepared.config, frame.submap_extra_m)
    ti = prepared.agent_ids.index(target_id)
    keep[ti] = False
    return np.concatenate([[ti], np.flatnonzero(keep)]).astype(np.int64)


def all_agent_vectors(prepared: PreparedScene, frame: TargetFrame):
    """(A, V, F) vectors in ``frame``, (A, V) mask and (A, 3) poses (last observed position and heading, in
    ``frame``) of every agent of the scene."""
    cfg, hist = prepared.config, prepared.hist
    a_count, h = hist.shape[:2]
    v_dim = cfg.max_vectors
    valid = hist[:, :, VALID] > 0.5
    local = frame.to_local(hist[:, :, :2])  # (A, H, 2)
    vel = frame.dir_to_local(hist[:, :, VX : VX + 2])
    order = np.argsort(~valid, axis=1, kind="stable")  # valid steps first, in time order
    count = valid.sum(1)
    n_vec = max(h - 1, 1)
    s_idx = order[:, :n_vec]
    e_idx = order[:, 1 : n_vec + 1] if h > 1 else order[:, :1]
    vmask = np.arange(n_vec)[None, :] < (count - 1)[:, None]
    single = count == 1  # one observation: a zero-length vector at that point
    e_idx = np.where(single[:, None] & (np.arange(n_vec) == 0)[None, :], s_idx, e_idx)
    vmask[single, 0] = True
    take = lambda arr, idx: np.take_along_axis(arr, idx[:, :, None], axis=1)  # noqa: E731
    out = np.zeros((a_count, v_dim, F.NUM_FEATURES), dtype=np.float32)
    out[:] = prepared.agent_attr[:, None, :]
    out[:, :n_vec, F.START] = take(local, s_idx)
    out[:, :n_vec, F.END] = take(local, e_idx)
    t_s = (np.arange(h) - (h - 1)) * prepared.scene.dt_s
    out[:, :n_vec, F.T_START] = t_s[s_idx]
    out[:, :n_vec, F.T_END] = t_s[e_idx]
    out[:, :n_vec, F.VEL] = take(vel, e_idx)
    out[:, :, F.POSITION] = np.arange(v_dim) / v_dim
    mask = np.zeros((a_count, v_dim), dtype=bool)
    mask[:, :n_vec] = vmask
    out[~mask] = 0.0
    rows = np.arange(a_count)
    last_step = np.where(count > 0, order[rows, count - 1], 0)
    heading = frame.heading_to_local(hist[rows, last_step, HEADING])
    return out, mask, np.concatenate([local[rows, last_step], heading[:, None]], axis=1)


def kept_segments(prepared: PreparedScene, frame: TargetFrame, local: np.ndarray) -> np.ndarray:
    """(S,) bool: segments (points ``local`` (S, Q, 2) in ``frame``) with a point in the submap and at least one
    real vector (a single real point is padding for every graph: not worth a row)."""
    inside = in_submap(local, prepared.config, frame.submap_extra_m) & prepared.seg_mask
    return inside.any(axis=1) & prepared.seg_mask[:, 1:].any(axis=1)


def segment_vectors(prepared: PreparedScene, local: np.ndarray, keep: np.ndarray):
    """Vectors (S_k, V, F), mask (S_k, V) and poses (S_k, 3) of the segments ``keep`` ((S,) bool) whose points
    ``local`` (S_k, Q, 2) are in one frame."""
    pmask, attr = prepared.seg_mask[keep], prepared.seg_attr[keep]
    q = local.shape[1]
    v_dim = prepared.config.max_vectors
    out = np.zeros((len(local), v_dim, F.NUM_FEATURES), dtype=np.float32)
    out[:] = attr[:, None, :]
    out[:, : q - 1, F.START] = local[:, :-1]
    out[:, : q - 1, F.END] = local[:, 1:]
    out[:, :, F.POSITION] = np.arange(v_dim) / v_dim
    mask = np.zeros((len(local), v_dim), dtype=bool)
    mask[:, : q - 1] = pmask[:, 1:]
    out[~mask] = 0.0
    return out, mask, segment_poses(local, pmask)
