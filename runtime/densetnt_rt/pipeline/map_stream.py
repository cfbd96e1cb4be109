"""What a stream of frames of one map keeps for a ``model.map_context: map`` model, whose map polylines and goal
contexts depend on the map alone: each map segment's encoding and each goal cell's context, so the next frame
encodes only its agents (and the segments and cells no earlier frame had).

A segment's encoding depends on the segments within the global graph's radius of it, and a cell's context on the
elements within the goal radius; both are kept as first computed (segments from the whole prepared region of that
frame, cells from its scene row). Near a target
(where its goals are) that row holds every such neighbour in every frame, so the kept values equal what a cold
frame computes (to float tolerance); near the edge of an earlier row they may differ slightly, which
tests/export/test_map_stream.py bounds. A changed segment attribute (a traffic signal) starts the store over.
What no frame used for ``keep_frames`` frames is dropped (:meth:`MapStore.commit`), so a long drive keeps the
store's size to the map around its recent frames.
"""

from __future__ import annotations

import numpy as np

from densetnt_rt.backend import NUM_STAGES
from densetnt_rt.pipeline.shared_context import ContextCache
from densetnt_rt.timing import NO_TIMER
from densetnt_rt.vectorise.prepared import PreparedScene
from densetnt_rt.vectorise.scene_row import SceneRow, map_segment_rows

# frames (at 10 Hz: 5 s) a kept segment or cell may go unused before it is dropped; the region a frame encodes
# reaches ~20 m beyond its submaps, so a segment entering a submap was usually encoded a few frames earlier
KEEP_FRAMES = 50


class MapStore:
    """The kept encodings of one map's segments and the kept goal contexts of its cells (per stage)."""

    def __init__(self) -> None:
        self.clear()
        self.map_calls = 0  # encode_map calls made (a frame that had every segment makes none)
        self.frame = 0  # frames committed

    def clear(self) -> None:
        self.ids = np.zeros(0, np.int64)  # (K,) sorted segment ids (MapGeometry indices)
        self.attr = np.zeros((0, 0), np.float32)  # (K, F) each one's attributes when encoded
        self.x = np.zeros((0, 0), np.float32)  # (K, H) sub-graph features
        self.el = np.zeros((0, NUM_STAGES, 0), np.float32)  # (K, S, H) frame-free element features
        self.used = np.zeros(0, np.int64)  # (K,) the last frame whose row held each segment
        self.contexts = [(np.zeros(0, np.int64), np.zeros((0, 0), np.float32)) for _ in range(NUM_STAGES)]
        self.context_used = [np.zeros(0, np.int64) for _ in range(NUM_STAGES)]  # (U,) per stage, as ``used``
        self._pending: list[ContextCache] = []

    def encode(self, backend, row: SceneRow, prepared: PreparedScene, timer=NO_TIMER) -> np.ndarray:
        """The row's element features (1, S, P, E), poses in the row's frame: the map segments' from the store, the
        agents' from one encode_agents call. When some of the row's segments are new, every segment of the
        prepared region (about 20 m wider than the submaps, so the next frames find theirs) is encoded first and
        the new ones kept. ``backend``: a :class:`~densetnt_rt.backend.Backend` that is also a
        :class:`~densetnt_rt.backend.MapStream`."""
        assert prepared.seg_ids is not None and row.segments is not None  # a stream prepares from MapGeometry
        a, m = row.n_agents, slice(row.n_agents, None)
        if len(row.segments) == 0:  # no map near the targets: nothing to keep
            with timer.stage("encoder"):
                return backend.encode(row.vectors, row.vector_mask, row.polyline_mask, row.row_poses)[0]
        ids, attr = prepared.seg_ids[row.segments], prepared.seg_attr[row.segments]
        pos, known = self._find(ids)
        if known.any() and (self.attr[pos[known]] != attr[known]).any():  # a signal changed: start over
            self.clear()
            pos, known = self._find(ids)
        if not known.all():
            vectors, vmask, pmask, poses = map_segment_rows(prepared, row.frames[0])
            with timer.stage("encoder"):
                x, el = backend.encode_map(vectors, vmask, pmask, poses)
            self.map_calls += 1
            new = ~self._find(prepared.seg_ids)[1]
            h = x.shape[-1]
            self._add(prepared.seg_ids[new], prepared.seg_attr[new], x[0, new], el[0][:, new, :h].transpose(1, 0, 2))
            pos, known = self._find(ids)
        self.used[pos] = self.frame
        map_x, map_el = self.x[pos][None], self.el[pos].transpose(1, 0, 2)[None]  # (1, M, H), (1, S, M, H)
        with timer.stage("encoder"):
            agents, _ = backend.encode_agents(
                row.vectors[:, :a],
                row.vector_mask[:, :a],
                row.polyline_mask[:, :a],
                row.row_poses[:, :a],
                map_x,
                row.row_poses[:, m],
                row.polyline_mask[:, m],
            )
        poses = np.broadcast_to(row.row_poses[:, None, m], (*map_el.shape[:3], 4))
        return np.concatenate([agents, np.concatenate([map_el, poses], -1)], 2)

    def stored_contexts(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per stage the kept cells' keys (U,) sorted int64 and contexts (U, H) float32."""
        return self.contexts

    def keep(self, cache: ContextCache) -> None:
        """Remember ``cache``: :meth:`commit` keeps the contexts it computed."""
        self._pending.append(cache)

    def commit(self, keep_frames: int = KEEP_FRAMES) -> None:
        """Keep the contexts the frame's caches computed (after the frame's predictions), then drop the segments
        and cells that no frame of the last ``keep_frames`` (>= 1, this one included) used."""
        for cache in self._pending:
            for s in range(NUM_STAGES):
                keys, values = cache.lattice_done(s)
                old_k, old_v = self.contexts[s]
                new = ~np.isin(keys, old_k)
                if new.any():  # merged and re-sorted only when the frame computed cells no frame had
                    k = np.concatenate([old_k, keys[new]])
                    v = np.concatenate([old_v.reshape(len(old_k), -1), values[new]]) if len(old_k) else values[new]
                    used = np.concatenate([self.context_used[s], np.full(int(new.sum()), self.frame)])
                    order = np.argsort(k, kind="stable")
                    self.contexts[s] = (k[order], np.ascontiguousarray(v[order]))
                    self.context_used[s] = used[order]
                k, used = self.contexts[s][0], self.context_used[s]
                used[np.isin(k, cache.keys, assume_unique=True)] = self.frame  # every cell asked for, kept or new
        self._pending = []
        self.frame += 1
        self._drop_older_than(self.frame - max(1, keep_frames))

    def _drop_older_than(self, frame: int) -> None:
        """Drop the segments and cells last used before ``frame``."""
        keep = self.used >= frame
        if not keep.all():
            self.ids, self.attr, self.x, self.el = self.ids[keep], self.attr[keep], self.x[keep], self.el[keep]
            self.used = self.used[keep]
        for s in range(NUM_STAGES):
            keep = self.context_used[s] >= frame
            if not keep.all():
                k, v = self.contexts[s]
                self.contexts[s] = (k[keep], v[keep])
                self.context_used[s] = self.context_used[s][keep]

    def _find(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pos = np.minimum(np.searchsorted(self.ids, ids), max(len(self.ids) - 1, 0))
        known = (self.ids[pos] == ids) if len(self.ids) else np.zeros(len(ids), bool)
        return pos, known

    def _add(self, ids, attr, x, el) -> None:
        if len(self.ids) == 0:
            self.attr, self.x, self.el = attr[:0], x[:0], el[:0]
        order = np.argsort(np.concatenate([self.ids, ids]), kind="stable")
        self.ids = np.concatenate([self.ids, ids])[order]
        self.attr = np.concatenate([self.attr, attr])[order]
        self.x = np.concatenate([self.x, x])[order]
        self.el = np.concatenate([self.el, el])[order]
        self.used = np.concatenate([self.used, np.full(len(ids), self.frame)])[order]
