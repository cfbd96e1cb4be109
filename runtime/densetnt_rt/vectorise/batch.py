"""The vectoriser's output: padded arrays in exactly the layout the encoder graph takes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt_rt.vectorise.frame import TargetFrame


@dataclass(frozen=True)
class VectorBatch:
    """B targets of one scene.

    vectors: (B, P, V, F) float32 (layout in :mod:`densetnt_rt.vectorise.features`);
    vector_mask: (B, P, V) bool, True for real vectors; polyline_mask: (B, P) bool, True for real polylines.
    Polyline 0 of every row is the target's own history; polylines 1..num_agents-1 are other agents, the
    rest are map segments. num_agents: (B,) int64. frames: the B target frames (to go back to the world).
    poses: (B, P, 4) float32 every polyline's pose (x, y, cos, sin) in the target frame (zero for padding; see
    :mod:`densetnt_rt.vectorise.poses`). routes: (B, P, R) float32 every polyline's lane route features
    (:mod:`densetnt_rt.vectorise.lane_route`) when the vectoriser gives them (``lane_route``), else None.
    """

    vectors: np.ndarray
    vector_mask: np.ndarray
    polyline_mask: np.ndarray
    num_agents: np.ndarray
    frames: tuple[TargetFrame, ...]
    target_ids: tuple[str, ...]
    poses: np.ndarray
    routes: np.ndarray | None = None

    @property
    def size(self) -> int:
        return int(self.vectors.shape[0])

    def row(self, b: int) -> VectorBatch:
        """Target ``b`` alone, trimmed to its own polylines: (1, P_b, V, F)."""
        p = int(self.polyline_mask[b].sum())
        return VectorBatch(
            vectors=self.vectors[b : b + 1, :p],
            vector_mask=self.vector_mask[b : b + 1, :p],
            polyline_mask=self.polyline_mask[b : b + 1, :p],
            num_agents=self.num_agents[b : b + 1],
            frames=(self.frames[b],),
            target_ids=(self.target_ids[b],),
            poses=self.poses[b : b + 1, :p],
            routes=None if self.routes is None else self.routes[b : b + 1, :p],
        )


def stack_rows(
    rows: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pad per-target (P_b, V, F) vectors, (P_b, V) masks and (P_b, 4) poses to one (B, P, V, F) batch, its
    (B, P, V) vector mask, (B, P) polyline mask and (B, P, 4) poses."""
    p_max = max(1, max(v.shape[0] for v, _, _ in rows))
    v_dim, f_dim = rows[0][0].shape[1:]
    vectors = np.zeros((len(rows), p_max, v_dim, f_dim), dtype=np.float32)
    vmask = np.zeros((len(rows), p_max, v_dim), dtype=bool)
    poses = np.zeros((len(rows), p_max, 4), dtype=np.float32)
    for b, (v, m, q) in enumerate(rows):
        vectors[b, : len(v)] = v
        vmask[b, : len(m)] = m
        poses[b, : len(q)] = q
    return vectors, vmask, np.asarray(vmask.any(axis=2)), poses


def stack_routes(routes: list[np.ndarray], p_max: int) -> np.ndarray:
    """Per-target (P_b, R) lane route features -> (B, p_max, R) float32 (padding zero)."""
    out = np.zeros((len(routes), p_max, routes[0].shape[1]), dtype=np.float32)
    for b, r in enumerate(routes):
        out[b, : len(r)] = r
    return out
