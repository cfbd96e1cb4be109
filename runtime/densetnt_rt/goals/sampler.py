"""Goal candidates for each target, in its local frame: dense (DenseTNT) or sparse lane anchors (TNT)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from densetnt_rt.goals.config import GoalConfig
from densetnt_rt.goals.envelope import envelope_cells
from densetnt_rt.goals.grid import grid_in_disk, grid_in_polygon, grid_near_segments, unique_cells
from densetnt_rt.scene.model import VX
from densetnt_rt.vectorise.frame import TargetFrame
from densetnt_rt.vectorise.prepared import PreparedScene
from densetnt_rt.vectorise.vectoriser import in_submap, submap_distance_m, target_frame

MAX_HALF_WIDTH_M = 10.0  # wider "lanes" are map errors; the vectoriser's region margin covers this reach


@dataclass(frozen=True)
class GoalBatch:
    """points: (B, G, 2) float32 local candidates, mask: (B, G) bool, fallback: (B,) bool (no map goals); dense
    goals also have cells (B, G, 2) int64 each candidate's lattice cell (the scene lattice's world cells, which
    every target shares, or the target lattice's own) and on_lattice (B, G) bool whether the candidate is its
    cell's point (not so for a target's own position on the scene lattice, whose cell is then meaningless);
    both None for sparse anchors."""

    points: np.ndarray
    mask: np.ndarray
    fallback: np.ndarray
    cells: np.ndarray | None = None
    on_lattice: np.ndarray | None = None

    def row(self, b: int) -> np.ndarray:
        """(G_b, 2) float32 real candidates of target ``b``."""
        return self.points[b, self.mask[b]]

    def take(self, b: int) -> GoalBatch:
        """Target ``b`` alone, trimmed to its own candidates (real ones come first): (1, G_b, 2)."""
        g = max(1, int(self.mask[b].sum()))
        cells = None if self.cells is None else self.cells[b : b + 1, :g]
        on = None if self.on_lattice is None else self.on_lattice[b : b + 1, :g]
        return GoalBatch(self.points[b : b + 1, :g], self.mask[b : b + 1, :g], self.fallback[b : b + 1], cells, on)

    def subset(self, rows: np.ndarray) -> GoalBatch:
        """The targets ``rows`` (R,) int64, in that order, keeping the batch's width: (R, G, 2)."""
        cells = None if self.cells is None else self.cells[rows]
        on = None if self.on_lattice is None else self.on_lattice[rows]
        return GoalBatch(self.points[rows], self.mask[rows], self.fallback[rows], cells, on)


@dataclass(frozen=True)
class SceneMapCells:
    """The scene lattice's map cells (lanes, driveways, crosswalks) near any of a scene's targets, computed once
    for all of them: cells (N, 2) int64 unique, of the lattice whose cell (0, 0) is the world point anchor (2,)."""

    anchor: np.ndarray
    cells: np.ndarray

    def for_target(self, lattice: TargetFrame, config: GoalConfig) -> np.ndarray:
        """(N, 2) int64 the same cells in a target's scene-lattice frame (:func:`lattice_frame`)."""
        shift = np.round((self.anchor - lattice.origin) / config.spacing_m).astype(np.int64)
        return self.cells + shift


def sample_goals(prepared: PreparedScene, target_ids: Sequence[str], config: GoalConfig) -> GoalBatch:
    """Candidates for every target of ``target_ids`` (see :class:`GoalConfig`), padded into one batch. On the
    scene lattice the targets share one pass over the map (:class:`SceneMapCells`)."""
    rows, row_cells, row_on, fallback = [], [], [], []
    frames = [target_frame(prepared, tid) for tid in target_ids]
    on_scene_lattice = config.lattice == "scene" and config.mode == "dense" and len(frames) > 0
    scene_cells = scene_map_cells(prepared, frames, config) if on_scene_lattice else None
    for tid, frame in zip(target_ids, frames):
        pts, cells, on, used_fallback = _target_candidates(prepared, tid, frame, config, scene_cells)
        rows.append(pts)
        row_cells.append(cells)
        row_on.append(on)
        fallback.append(used_fallback)
    g = max(1, max(len(r) for r in rows))
    points = np.zeros((len(rows), g, 2), dtype=np.float32)
    mask = np.zeros((len(rows), g), dtype=bool)
    dense = config.mode == "dense"
    lattice_cells = np.zeros((len(rows), g, 2), dtype=np.int64) if dense else None
    on_lattice = np.zeros((len(rows), g), dtype=bool) if dense else None
    for b, (r, c, on) in enumerate(zip(rows, row_cells, row_on)):
        points[b, : len(r)] = r
        mask[b, : len(r)] = True
        if lattice_cells is not None and on_lattice is not None and c is not None and on is not None:
            lattice_cells[b, : len(r)], on_lattice[b, : len(r)] = c, on
    return GoalBatch(points, mask, np.array(fallback), lattice_cells, on_lattice)


def _target_candidates(
    prepared: PreparedScene,
    target_id: str,
    frame: TargetFrame,
    config: GoalConfig,
    scene_cells: SceneMapCells | None = None,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None, bool]:
    """(G, 2) float32 candidates of one target, their (G, 2) int64 cells and (G,) bool on_lattice
    (:class:`GoalBatch`; None for sparse anchors) and whether they are the fallback's: the map's, the free-space
    disk's and the kinematic envelope's cells deduplicated and clipped in one pass (then its own position, on the
    scene lattice); the fallback's, the disk's and the envelope's when the map has none."""
    lat = lattice_frame(frame, config)
    free = [_free_space_cells(lat, frame, config), _envelope_cells(prepared, target_id, lat, frame, config)]
    if config.mode == "sparse":
        pts = _sparse(prepared, frame, config)
        if len(pts):
            return pts, None, None, False
    else:
        map_cells, any_inside = _map_cells(prepared, lat, frame, config, scene_cells)
        if any_inside:
            pts, cells = _finish_cells([*map_cells, *free], lat, prepared, frame, config)
            return (*_with_own_position(pts, cells, lat is frame, config), False)
    pts, cells = _finish_cells(
        [_fallback_cells(prepared, target_id, lat, frame, config), *free], lat, prepared, frame, config
    )
    return (*_with_own_position(pts, cells, lat is frame, config), True)


def _map_cells(
    prepared: PreparedScene, lat: TargetFrame, frame: TargetFrame, config: GoalConfig, scene_cells: SceneMapCells | None
) -> tuple[list[np.ndarray], bool]:
    """A target's map cells (lists of (N_i, 2) int64 lattice cells, for :func:`_finish_cells`) and whether any lies
    inside its submap: its own pass over the map, or the scene's cells cut to the submap at once (the rest would
    only be clipped later: the same candidates)."""
    if scene_cells is None:
        cells = _dense_cells(prepared, lat, [frame], config)
        inside = (in_submap(_cell_points(c, lat, frame, config), prepared.config, frame.submap_extra_m) for c in cells)
        return cells, any(x.any() for x in inside)
    mine = scene_cells.for_target(lat, config)
    keep = in_submap(_cell_points(mine, lat, frame, config), prepared.config, frame.submap_extra_m)
    return [np.take(mine, np.flatnonzero(keep), axis=0)], bool(keep.any())


def _with_own_position(
    pts: np.ndarray, cells: np.ndarray, target_lattice: bool, config: GoalConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(G, 2) target-frame candidates and their cells -> the same with on_lattice (G,) bool, and the target's
    own position (0, 0) appended when there is no candidate at all (on the target lattice: its cell (0, 0)) or,
    on the scene lattice, when ``config.own_position`` wants it there."""
    on = np.ones(len(pts), dtype=bool)
    wanted = len(pts) == 0 or (config.own_position and not target_lattice)
    if not wanted or bool(((np.abs(pts[:, 0]) < 1e-6) & (np.abs(pts[:, 1]) < 1e-6)).any()):  # per column: fast
        return pts, cells, on
    return (
        np.concatenate([pts, np.zeros((1, 2), np.float32)]),
        np.concatenate([cells, np.zeros((1, 2), np.int64)]),  # the target lattice's cell (0, 0); else never read
        np.concatenate([on, [target_lattice]]),
    )


def lattice_frame(frame: TargetFrame, config: GoalConfig) -> TargetFrame:
    """The frame the goal grid is laid out in: the target's own, or (scene lattice) the world axes shifted to the
    scene cell nearest the target, so cell (i, j) of it is world cell (i, j) + that cell for every target."""
    if config.lattice == "target":
        return frame
    anchor = np.round(frame.origin / config.spacing_m) * config.spacing_m
    return TargetFrame(origin=anchor, heading_rad=np.pi / 2)  # heading +y: no rotation


def _cell_points(cells: np.ndarray, lattice: TargetFrame, frame: TargetFrame, config: GoalConfig) -> np.ndarray:
    """(N, 2) int64 cells of ``lattice`` -> (N, 2) float64 points in the target frame."""
    return _from_lattice(cells * config.spacing_m, lattice, frame)


def _from_lattice(points: np.ndarray, lattice: TargetFrame, frame: TargetFrame) -> np.ndarray:
    """(..., 2) lattice-frame points -> (..., 2) float64 points in the target frame (as given on its own grid)."""
    return points if lattice is frame else frame.to_local(lattice.to_world(points))


def _to_lattice(points: np.ndarray, lattice: TargetFrame, frame: TargetFrame) -> np.ndarray:
    """(..., 2) target-frame points -> (..., 2) float64 points in the lattice frame."""
    return points if lattice is frame else lattice.to_local(frame.to_world(points))


def sample_target_goals(prepared: PreparedScene, frame: TargetFrame, config: GoalConfig) -> np.ndarray:
    """(G, 2) float32 candidates on the map (lanes, driveways, crosswalks) inside the submap, without the
    free-space disk; may be empty (the target then takes the fallback)."""
    if config.mode == "sparse":
        return _sparse(prepared, frame, config)
    lat = lattice_frame(frame, config)
    return _finish(_dense_cells(prepared, lat, [frame], config), lat, prepared, frame, config)


def _free_space_cells(lattice: TargetFrame, frame: TargetFrame, config: GoalConfig) -> np.ndarray:
    """(N, 2) int64 lattice cells within ``free_space_radius_m`` of the target, map or not; none in sparse mode
    (TNT's anchors stay on the lanes)."""
    if config.mode != "dense" or config.free_space_radius_m <= 0:
        return np.zeros((0, 2), dtype=np.int64)
    return grid_in_disk(_to_lattice(np.zeros(2), lattice, frame), config.free_space_radius_m, config.spacing_m)


def _envelope_cells(
    prepared: PreparedScene, target_id: str, lattice: TargetFrame, frame: TargetFrame, config: GoalConfig
) -> np.ndarray:
    """(N, 2) int64 lattice cells of the target's kinematic envelope (none when ``envelope_horizon_s`` is 0 or in
    sparse mode); laid out in the target frame, snapped to the scene lattice's nearest cells there. Only the cells
    within the submap's bounding box (plus two cells, more than a snap moves one) are laid out: every candidate
    is clipped to the submap (:func:`_finish_cells`), so the others never count."""
    if config.mode != "dense" or config.envelope_horizon_s <= 0:
        return np.zeros((0, 2), dtype=np.int64)
    i = prepared.agent_ids.index(target_id)
    speed_mps = float(np.hypot(*prepared.hist[i, -1, VX : VX + 2]))
    vcfg, pad = prepared.config, 2.0 * config.spacing_m
    ahead = vcfg.center_ahead_m + frame.submap_extra_m
    box = (
        -vcfg.radius_m - pad,
        vcfg.radius_m + pad,
        vcfg.center_ahead_m - vcfg.radius_m - pad,
        ahead + vcfg.radius_m + pad,
    )
    cells = envelope_cells(speed_mps, config, box)
    if lattice is frame:
        return cells
    return np.round(_to_lattice(cells * config.spacing_m, lattice, frame) / config.spacing_m).astype(np.int64)


def _dense_cells(
    prepared: PreparedScene, lattice: TargetFrame, frames: Sequence[TargetFrame], config: GoalConfig
) -> list[np.ndarray]:
    """(N_i, 2) int64 lattice cells (not unique, not clipped to the submap) on lanes, driveways and crosswalks
    near the submap of any target of ``frames`` (one target's, or a scene's on the scene lattice)."""
    vcfg, s = prepared.config, config.spacing_m
    margin = s * np.sqrt(2.0) / 2.0

    def near(points: np.ndarray, limit_m: np.ndarray) -> np.ndarray:  # (N, 2) lattice points -> (N,) bool
        out = np.zeros(len(points), bool)
        for f in frames:
            out |= submap_distance_m(_from_lattice(points, lattice, f), vcfg, f.submap_extra_m) <= limit_m
        return out

    def near_polygon(poly: np.ndarray) -> bool:  # (E, 2) world
        for f in frames:
            local = f.to_local(poly)
            if submap_distance_m(local, vcfg, f.submap_extra_m).min() <= vcfg.radius_m + np.ptp(local, axis=0).max():
                return True
        return False

    cells = []
    if len(prepared.lane_points):
        pts = lattice.to_local(prepared.lane_points)
        owner, k = prepared.lane_owner, prepared.lane_k
        same = (owner[1:] == owner[:-1]) & (k[1:] == k[:-1] + 1)
        a, b = pts[:-1][same], pts[1:][same]
        half_width = np.minimum(0.5 * prepared.lane_width_m[owner[:-1][same]], MAX_HALF_WIDTH_M)
        reach = half_width + margin
        keep = near(0.5 * (a + b), vcfg.radius_m + reach + s)  # half a segment (<= 0.5 point spacing) <= s
        cells.append(grid_near_segments(a[keep], b[keep], reach[keep], s))
    polygons = []
    if config.include_driveways:
        polygons += [p.points for p in prepared.scene.map.driveways]
    if config.include_crosswalks:
        polygons += [p.points for p in prepared.scene.map.crosswalks]
    for poly in polygons:
        if near_polygon(poly):
            cells.append(grid_in_polygon(lattice.to_local(poly), s))
    return cells


def scene_map_cells(prepared: PreparedScene, frames: Sequence[TargetFrame], config: GoalConfig) -> SceneMapCells:
    """The map cells of the scene lattice for the targets of ``frames`` at once: what :func:`_dense_cells` gives
    each of them, before its submap clip, for all of them. Laid out around the first target's lattice anchor
    (small coordinates); a polygon is rasterised when it comes near any target's submap."""
    lat = lattice_frame(frames[0], config)
    cells = _dense_cells(prepared, lat, frames, config)
    return SceneMapCells(lat.origin, unique_cells(np.concatenate(cells)) if cells else np.zeros((0, 2), np.int64))


def _sparse(prepared: PreparedScene, frame: TargetFrame, config: GoalConfig) -> np.ndarray:
    """Lane-centreline anchors every ``sparse_spacing_m`` (TNT)."""
    if len(prepared.lane_points) == 0:
        return np.zeros((0, 2), dtype=np.float32)
    step = max(1, int(round(config.sparse_spacing_m / prepared.config.point_spacing_m)))
    pts = frame.to_local(prepared.lane_points[prepared.lane_k % step == 0])
    pts = pts[in_submap(pts, prepared.config, frame.submap_extra_m)]
    q = np.round(pts / 0.1).astype(np.int64)  # dedupe anchors of overlapping lanes at 10 cm
    _, keep = np.unique(q, axis=0, return_index=True)
    return pts[np.sort(keep)].astype(np.float32)


def fallback_goals(prepared: PreparedScene, target_id: str, frame: TargetFrame, config: GoalConfig) -> np.ndarray:
    """(G, 2) float32 grid points within ``fallback_radius_m`` of the constant-velocity path (never empty)."""
    lat = lattice_frame(frame, config)
    out = _finish([_fallback_cells(prepared, target_id, lat, frame, config)], lat, prepared, frame, config)
    return out if len(out) else np.zeros((1, 2), dtype=np.float32)


def _fallback_cells(
    prepared: PreparedScene, target_id: str, lattice: TargetFrame, frame: TargetFrame, config: GoalConfig
) -> np.ndarray:
    """(N, 2) int64 lattice cells within ``fallback_radius_m`` of the constant-velocity path over
    ``fallback_horizon_s``."""
    i = prepared.agent_ids.index(target_id)
    vel = frame.dir_to_local(prepared.hist[i, -1, VX : VX + 2])
    ends = _to_lattice(np.stack([np.zeros(2), vel * config.fallback_horizon_s]), lattice, frame)
    return grid_near_segments(ends[:1], ends[1:], np.array([config.fallback_radius_m]), config.spacing_m)


def _finish(
    cells: list[np.ndarray], lattice: TargetFrame, prepared: PreparedScene, frame: TargetFrame, config: GoalConfig
) -> np.ndarray:
    """(G, 2) float32 target-frame points of the unique lattice ``cells`` inside the target's submap."""
    return _finish_cells(cells, lattice, prepared, frame, config)[0]


def _finish_cells(
    cells: list[np.ndarray], lattice: TargetFrame, prepared: PreparedScene, frame: TargetFrame, config: GoalConfig
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_finish` and the (G, 2) int64 cells of its points: the scene lattice's world cells (its cell (0, 0)
    at the world origin), or the target lattice's own."""
    if not cells:
        return np.zeros((0, 2), dtype=np.float32), np.zeros((0, 2), dtype=np.int64)
    unique = unique_cells(np.concatenate(cells))
    pts = _cell_points(unique, lattice, frame, config)
    inside = np.flatnonzero(in_submap(pts, prepared.config, frame.submap_extra_m))
    shift = 0 if lattice is frame else np.round(lattice.origin / config.spacing_m).astype(np.int64)
    return np.take(pts, inside, axis=0).astype(np.float32), np.take(unique, inside, axis=0) + shift
