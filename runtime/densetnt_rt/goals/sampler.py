"""Goal candidates for each target, in its local frame: dense (DenseTNT) or sparse lane anchors (TNT)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from densetnt_rt.goals.config import GoalConfig
from densetnt_rt.goals.grid import grid_in_disk, grid_in_polygon, grid_near_segments, unique_cells
from densetnt_rt.scene.model import VX
from densetnt_rt.vectorise.frame import TargetFrame
from densetnt_rt.vectorise.prepared import PreparedScene
from densetnt_rt.vectorise.vectoriser import in_submap, target_frame


MAX_HALF_WIDTH_M = 10.0  # wider "lanes" are map errors; the vectoriser's region margin covers this reach


@dataclass(frozen=True)
class GoalBatch:
    """points: (B, G, 2) float32 local candidates, mask: (B, G) bool, fallback: (B,) bool (no map goals)."""

    points: np.ndarray
    mask: np.ndarray
    fallback: np.ndarray

    def row(self, b: int) -> np.ndarray:
        """(G_b, 2) float32 real candidates of target ``b``."""
        return self.points[b, self.mask[b]]


def sample_goals(prepared: PreparedScene, target_ids: Sequence[str], config: GoalConfig) -> GoalBatch:
    """Candidates for every target of ``target_ids`` (see :class:`GoalConfig`), padded into one batch."""
    rows, fallback = [], []
    for tid in target_ids:
        frame = target_frame(prepared, tid)
        pts = sample_target_goals(prepared, frame, config)
        used_fallback = len(pts) == 0
        if used_fallback:
            pts = fallback_goals(prepared, tid, frame, config)
        rows.append(with_free_space(pts, prepared, config))
        fallback.append(used_fallback)
    g = max(1, max(len(r) for r in rows))
    points = np.zeros((len(rows), g, 2), dtype=np.float32)
    mask = np.zeros((len(rows), g), dtype=bool)
    for b, r in enumerate(rows):
        points[b, : len(r)] = r
        mask[b, : len(r)] = True
    return GoalBatch(points, mask, np.array(fallback))


def sample_target_goals(prepared: PreparedScene, frame: TargetFrame, config: GoalConfig) -> np.ndarray:
    """(G, 2) float32 candidates on the map (lanes, driveways, crosswalks) inside the submap; may be empty (the
    target then takes the fallback). :func:`sample_goals` adds the free-space disk to either."""
    if config.mode == "sparse":
        return _sparse(prepared, frame, config)
    return _dense(prepared, frame, config)


def _dense(prepared: PreparedScene, frame: TargetFrame, config: GoalConfig) -> np.ndarray:
    vcfg, s = prepared.config, config.spacing_m
    margin = s * np.sqrt(2.0) / 2.0
    centre = np.array([0.0, vcfg.center_ahead_m])
    cells = []
    if len(prepared.lane_points):
        pts = frame.to_local(prepared.lane_points)
        owner, k = prepared.lane_owner, prepared.lane_k
        same = (owner[1:] == owner[:-1]) & (k[1:] == k[:-1] + 1)
        a, b = pts[:-1][same], pts[1:][same]
        half_width = np.minimum(0.5 * prepared.lane_width_m[owner[:-1][same]], MAX_HALF_WIDTH_M)
        reach = half_width + margin
        near = np.linalg.norm(0.5 * (a + b) - centre, axis=1) <= vcfg.radius_m + reach + s
        cells.append(grid_near_segments(a[near], b[near], reach[near], s))
    polygons = []
    if config.include_driveways:
        polygons += [p.points for p in prepared.scene.map.driveways]
    if config.include_crosswalks:
        polygons += [p.points for p in prepared.scene.map.crosswalks]
    for poly in polygons:
        local = frame.to_local(poly)
        if np.linalg.norm(local - centre, axis=1).min() <= vcfg.radius_m + np.ptp(local, axis=0).max():
            cells.append(grid_in_polygon(local, s))
    return _finish(cells, s, prepared)


def _sparse(prepared: PreparedScene, frame: TargetFrame, config: GoalConfig) -> np.ndarray:
    """Lane-centreline anchors every ``sparse_spacing_m`` (TNT)."""
    if len(prepared.lane_points) == 0:
        return np.zeros((0, 2), dtype=np.float32)
    step = max(1, int(round(config.sparse_spacing_m / prepared.config.point_spacing_m)))
    pts = frame.to_local(prepared.lane_points[prepared.lane_k % step == 0])
    pts = pts[in_submap(pts, prepared.config)]
    q = np.round(pts / 0.1).astype(np.int64)  # dedupe anchors of overlapping lanes at 10 cm
    _, keep = np.unique(q, axis=0, return_index=True)
    return pts[np.sort(keep)].astype(np.float32)


def fallback_goals(prepared: PreparedScene, target_id: str, frame: TargetFrame, config: GoalConfig) -> np.ndarray:
    """(G, 2) float32 grid points within ``fallback_radius_m`` of the constant-velocity path (never empty)."""
    i = prepared.agent_ids.index(target_id)
    vel = frame.dir_to_local(prepared.hist[i, -1, VX : VX + 2])
    end = vel * config.fallback_horizon_s
    s = config.spacing_m
    cells = grid_near_segments(np.zeros((1, 2)), end[None], np.array([config.fallback_radius_m]), s)
    out = _finish([cells], s, prepared)
    return out if len(out) else np.zeros((1, 2), dtype=np.float32)


def with_free_space(points: np.ndarray, prepared: PreparedScene, config: GoalConfig) -> np.ndarray:
    """``points`` (G, 2) float32 (multiples of ``spacing_m``) and the grid within ``free_space_radius_m`` of the
    target, map or not (dense mode only: TNT's anchors stay on the lanes) -> (G', 2) float32."""
    if config.mode != "dense" or config.free_space_radius_m <= 0:
        return points
    s = config.spacing_m
    disk = grid_in_disk(np.zeros(2), config.free_space_radius_m, s)
    return _finish([np.round(points / s).astype(np.int64), disk], s, prepared)


def _finish(cells: list[np.ndarray], spacing_m: float, prepared: PreparedScene) -> np.ndarray:
    if not cells:
        return np.zeros((0, 2), dtype=np.float32)
    pts = unique_cells(np.concatenate(cells)) * spacing_m
    return pts[in_submap(pts, prepared.config)].astype(np.float32)
