"""One encoder row for every target of a scene (scene models: ``VectoriserConfig.frame == "polyline"``).

In polyline frames a polyline's vectors do not depend on the target, so the targets' submaps can be encoded
together: the row holds the union of their polylines (agents first, then map segments), with poses in one frame
(the first target's; a scene encoder sees only relative poses). Each target then reads its own polylines out of
the encoded row (``rows``, its own track first) with their poses in its own frame (``poses``), exactly the
polylines and poses :func:`~densetnt_rt.vectorise.vectoriser.vectorise_targets` would give it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from densetnt_rt.vectorise.frame import TargetFrame
from densetnt_rt.vectorise.poses import pose_features, to_polyline_frames
from densetnt_rt.vectorise.prepared import PreparedScene
from densetnt_rt.vectorise.vectoriser import (
    all_agent_vectors,
    kept_agents,
    kept_segments,
    polyline_routes,
    segment_vectors,
    target_frame,
)


@dataclass(frozen=True)
class SceneRow:
    """vectors (1, P, V, F) float32 in polyline frames, vector_mask (1, P, V) bool, polyline_mask (1, P) bool,
    poses (1, P, 4) float32 in the first target's frame; per target b: rows[b] (P_b,) int64 its polylines in the
    row (its own track first), poses[b] (P_b, 4) float32 theirs in its frame, frames[b] its frame. The row's
    first ``n_agents`` polylines are agents, the rest the map segments ``segments`` (M,) int64 (into the prepared
    scene's segments). routes[b] (P_b, R) float32: its polylines' lane route features (``lane_route`` only)."""

    vectors: np.ndarray
    vector_mask: np.ndarray
    polyline_mask: np.ndarray
    row_poses: np.ndarray
    rows: tuple[np.ndarray, ...]
    poses: tuple[np.ndarray, ...]
    frames: tuple[TargetFrame, ...]
    target_ids: tuple[str, ...]
    n_agents: int = 0
    segments: np.ndarray | None = None
    routes: tuple[np.ndarray, ...] | None = None


def scene_row(prepared: PreparedScene, target_ids: Sequence[str]) -> SceneRow:
    """The union of the submaps of ``target_ids`` as one row, and each target's part of it."""
    frames = [target_frame(prepared, t) for t in target_ids]
    f0 = frames[0]
    av, am, ap = all_agent_vectors(prepared, f0)  # every agent, first target's frame
    world_last = f0.to_world(ap[:, :2])
    agent_sets, seg_keeps = [], []
    for tid, frame in zip(target_ids, frames):
        agent_sets.append(kept_agents(prepared, frame, tid, frame.to_local(world_last)))
        seg_keeps.append(kept_segments(prepared, frame, frame.to_local(prepared.seg_points)))
    agents = np.unique(np.concatenate(agent_sets))
    seg_any = np.logical_or.reduce(seg_keeps)
    segments = np.flatnonzero(seg_any)
    sv, sm, sp = segment_vectors(prepared, f0.to_local(prepared.seg_points[seg_any]), seg_any)
    vectors = np.concatenate([av[agents], sv])
    mask = np.concatenate([am[agents], sm])
    poses0 = np.concatenate([ap[agents], sp])  # (P, 3) first target's frame
    vectors = to_polyline_frames(vectors, mask, poses0)
    agent_pos = np.full(len(av), -1, dtype=np.int64)
    agent_pos[agents] = np.arange(len(agents))
    seg_pos = np.full(len(seg_any), -1, dtype=np.int64)
    seg_pos[segments] = len(agents) + np.arange(len(segments))
    world_xy = f0.to_world(poses0[:, :2])
    world_h = poses0[:, 2] - (np.pi / 2 - f0.heading_rad)
    rows, poses, routes = [], [], []
    for a_idx, keep, frame in zip(agent_sets, seg_keeps, frames):
        r = np.concatenate([agent_pos[a_idx], seg_pos[np.flatnonzero(keep)]])
        local = np.concatenate([frame.to_local(world_xy[r]), frame.heading_to_local(world_h[r])[:, None]], 1)
        rows.append(r)
        poses.append(pose_features(local))
        if prepared.config.lane_route:
            routes.append(polyline_routes(prepared, frame, len(a_idx), np.flatnonzero(keep)))
    return SceneRow(
        vectors=vectors[None],
        vector_mask=mask[None],
        polyline_mask=np.asarray(mask.any(axis=1))[None],
        row_poses=pose_features(poses0)[None],
        rows=tuple(rows),
        poses=tuple(poses),
        frames=tuple(frames),
        target_ids=tuple(target_ids),
        n_agents=len(agents),
        segments=segments,
        routes=tuple(routes) if prepared.config.lane_route else None,
    )


def map_segment_rows(prepared: PreparedScene, frame: TargetFrame):
    """Every map segment of ``prepared`` (its region, wider than any target's submap) as encoder rows:
    vectors (1, S, V, F) float32 in polyline frames, vector_mask (1, S, V) bool, polyline_mask (1, S) bool, poses
    (1, S, 4) float32 in ``frame``; what a stream keeps encoded ahead of the targets' submaps."""
    keep = np.ones(len(prepared.seg_points), dtype=bool)
    sv, sm, sp = segment_vectors(prepared, frame.to_local(prepared.seg_points), keep)
    vectors = to_polyline_frames(sv, sm, sp)
    return vectors[None], sm[None], np.asarray(sm.any(axis=1))[None], pose_features(sp)[None]
