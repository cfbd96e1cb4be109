"""The encoder's side of the pipeline: each target's encoded polylines as the scorers and completer read them,
from one encoder call per target (the paper's target frames) or one per scene (polyline frames), with the
shared goal context's cache and a stream's kept map work."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt_rt.backend import Backend
from densetnt_rt.pipeline.map_stream import MapStore
from densetnt_rt.pipeline.shared_context import ContextCache, TargetCells
from densetnt_rt.timing import NO_TIMER
from densetnt_rt.vectorise import VectorBatch
from densetnt_rt.vectorise.features import agent_polylines
from densetnt_rt.vectorise.prepared import PreparedScene
from densetnt_rt.vectorise.scene_row import SceneRow


@dataclass(frozen=True)
class Encoded:
    """One target's encoder output as the scorer and completer read it (or a batch's, B for 1): feats
    (1, S, P, E) float32, pmask (1, P) bool, ctx (1, S, H) float32; radius_m: the model's goal-to-map radius (0:
    none), which lets each call take only the elements near its goals (:mod:`~densetnt_rt.pipeline.keys`). With a
    shared goal context: the scene's ``cache`` and the rows of the targets' candidates in it (``slots`` (1, G)
    int64; padding: 0). ``goal_pmask`` (1, P) bool: the elements the goal scorer reads (a ``map_context: map``
    model's real map elements; None: ``pmask``); the completer reads ``pmask``. ``routes`` (1, P, R) float32:
    the elements' lane route features (a ``lane_route`` vectoriser's; None without)."""

    feats: np.ndarray
    pmask: np.ndarray
    ctx: np.ndarray
    radius_m: float = 0.0
    cache: ContextCache | None = None
    slots: np.ndarray | None = None
    goal_pmask: np.ndarray | None = None
    routes: np.ndarray | None = None

    @property
    def scored_pmask(self) -> np.ndarray:
        """(B, P) bool: the elements the goal scorer reads."""
        return self.pmask if self.goal_pmask is None else self.goal_pmask

    def subset(self, rows: np.ndarray) -> Encoded:
        """The targets ``rows`` (R,) int64 of a batch, in that order."""
        slots = None if self.slots is None else self.slots[rows]
        own = None if self.goal_pmask is None else self.goal_pmask[rows]
        routes = None if self.routes is None else self.routes[rows]
        return Encoded(
            self.feats[rows], self.pmask[rows], self.ctx[rows], self.radius_m, self.cache, slots, own, routes
        )


def goal_elements(vectors: np.ndarray, vector_mask: np.ndarray, polyline_mask: np.ndarray, map_only: bool):
    """(B, P) bool: the elements a goal reads: every real one, or (``map_only``) the real map ones."""
    if not map_only:
        return polyline_mask
    return polyline_mask & ~agent_polylines(vectors, vector_mask)


def encode_rows(
    backend: Backend, vectors: VectorBatch, timer=NO_TIMER, radius_m: float = 0.0, map_only: bool = False
) -> list[Encoded]:
    """One encoder call per target of ``vectors``, each trimmed to its own polylines; ``map_only``: its goals
    read the map elements only (``map_context: map``)."""
    out = []
    for b in range(vectors.size):
        row = vectors.row(b)
        with timer.stage("encoder"):
            feats, ctx = backend.encode(row.vectors, row.vector_mask, row.polyline_mask, row.poses)
        gmask = goal_elements(row.vectors, row.vector_mask, row.polyline_mask, map_only) if map_only else None
        out.append(Encoded(feats, row.polyline_mask, ctx, radius_m, goal_pmask=gmask, routes=row.routes))
    return out


def encode_scene(
    backend: Backend,
    row: SceneRow,
    timer=NO_TIMER,
    radius_m: float = 0.0,
    goal_cells: list[TargetCells] | None = None,
    spacing_m: float = 0.0,
    map_only: bool = False,
    stream: tuple[MapStore, PreparedScene] | None = None,
) -> list[Encoded]:
    """One encoder call for every target of a scene model's :class:`~densetnt_rt.vectorise.scene_row.SceneRow`;
    each target reads its polylines out of it, with their poses in its own frame in the last 4 columns. With
    ``goal_cells`` (per target, its candidates on the scene lattice of ``spacing_m`` and off it) the targets
    share one :class:`~densetnt_rt.pipeline.shared_context.ContextCache` (a shared-goal-context model);
    ``map_only``: the goals read the map elements only (``map_context: map``); ``stream``: (the map's
    :class:`~densetnt_rt.pipeline.map_stream.MapStore`, the frame's prepared scene) for such a model in a stream
    of frames: the kept map encodings and contexts are reused, new ones kept."""
    if stream is None:
        with timer.stage("encoder"):
            feats, _ = backend.encode(row.vectors, row.vector_mask, row.polyline_mask, row.row_poses)  # (1, S, P, E)
    else:
        feats = stream[0].encode(backend, row, stream[1], timer)
    gmask = goal_elements(row.vectors, row.vector_mask, row.polyline_mask, map_only)  # (1, P)
    cache = None
    if goal_cells is not None:
        stored = None if stream is None else stream[0].stored_contexts()
        cache = ContextCache(feats, gmask, row.frames[0], spacing_m, radius_m, goal_cells, stored)
        if stream is not None:
            stream[0].keep(cache)
    h = feats.shape[-1] - 4
    out = []
    for b, (rows, poses) in enumerate(zip(row.rows, row.poses)):
        f = feats[:, :, rows]  # (1, S, P_b, E), a copy: feats keeps the row's poses
        f[..., h:] = poses[None, None]
        ctx = np.ascontiguousarray(f[:, :, 0, :h])
        slots = None if cache is None else cache.target_slots[b][None]
        own = gmask[:, rows] if map_only else None
        routes = None if row.routes is None else row.routes[b][None]
        out.append(Encoded(f, np.ones((1, len(rows)), bool), ctx, radius_m, cache, slots, own, routes))
    return out


def stack_encoded(parts: list[Encoded]) -> Encoded:
    """Several targets' :class:`Encoded` as one batch, padded to the longest (padding masked); targets of one
    scene's context cache keep it, their slots stacked (B, G)."""
    b, (s, e), h = len(parts), (parts[0].feats.shape[1], parts[0].feats.shape[3]), parts[0].ctx.shape[2]
    p = max(x.feats.shape[2] for x in parts)
    feats = np.zeros((b, s, p, e), dtype=np.float32)
    pmask = np.zeros((b, p), dtype=bool)
    gmask = np.zeros((b, p), dtype=bool)
    ctx = np.zeros((b, s, h), dtype=np.float32)
    routes = np.zeros((b, p, parts[0].routes.shape[2]), np.float32) if parts[0].routes is not None else None
    for i, x in enumerate(parts):
        feats[i, :, : x.feats.shape[2]] = x.feats[0]
        pmask[i, : x.pmask.shape[1]] = x.pmask[0]
        gmask[i, : x.pmask.shape[1]] = x.scored_pmask[0]
        ctx[i] = x.ctx[0]
        if routes is not None and x.routes is not None:
            routes[i, : x.routes.shape[1]] = x.routes[0]
    own = None if all(x.goal_pmask is None for x in parts) else gmask
    cache, slots = parts[0].cache, None
    rows = [x.slots[0] for x in parts if x.cache is cache and x.slots is not None]
    if cache is not None and len(rows) == b:
        slots = np.zeros((b, max(len(r) for r in rows)), np.int64)
        for i, r in enumerate(rows):
            slots[i, : len(r)] = r
    else:
        cache = None
    return Encoded(feats, pmask, ctx, parts[0].radius_m, cache, slots, own, routes)
