"""The :class:`densetnt_rt.backend.Backend` protocol on numpy arrays, run by the eager torch modules (no grad).

Evaluation and benchmarks use it to run the runtime pipeline on a training checkpoint, before any export.
"""

from __future__ import annotations

import numpy as np
import torch

from densetnt.model.densetnt import DenseTNT


class TorchBackend:
    """``TorchBackend(model)``: numpy in, numpy out (float32 / bool / int64 as in the backend contract)."""

    def __init__(self, model: DenseTNT, device: str | torch.device = "cpu") -> None:
        self.device = torch.device(device)
        self.model = model.to(self.device).eval()
        self.has_shared_context = model.goal_context is not None
        self.has_map_stream = model.map_only

    def _t(self, x: np.ndarray) -> torch.Tensor:
        return torch.from_numpy(np.ascontiguousarray(x)).to(self.device)

    @staticmethod
    def _np(x: torch.Tensor) -> np.ndarray:
        return x.detach().to("cpu", torch.float32).numpy()

    @torch.no_grad()
    def encode(
        self, vectors: np.ndarray, vector_mask: np.ndarray, polyline_mask: np.ndarray, poses: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """``poses`` may be left out for a target-frame model (it reads none), as its exported graph does."""
        pose_t = None if poses is None else self._t(poses)
        elements, context = self.model.encode(self._t(vectors), self._t(vector_mask), self._t(polyline_mask), pose_t)
        return self._np(elements), self._np(context)

    @torch.no_grad()
    def encode_map(self, vectors, vector_mask, polyline_mask, poses) -> tuple[np.ndarray, np.ndarray]:
        x, elements = self.model.encode_map(
            self._t(vectors), self._t(vector_mask), self._t(polyline_mask), self._t(poses)
        )
        return self._np(x), self._np(elements)

    @torch.no_grad()
    def encode_agents(
        self, vectors, vector_mask, polyline_mask, poses, map_features, map_poses, map_mask
    ) -> tuple[np.ndarray, np.ndarray]:
        args = (vectors, vector_mask, polyline_mask, poses, map_features, map_poses, map_mask)
        elements, context = self.model.encode_agents(*(self._t(a) for a in args))
        return self._np(elements), self._np(context)

    @torch.no_grad()
    def score_goals(
        self,
        stage: np.ndarray,
        goals: np.ndarray,
        goal_mask: np.ndarray,
        element_features: np.ndarray,
        polyline_mask: np.ndarray,
        target_context: np.ndarray,
        prefixes: np.ndarray,
        prefix_mask: np.ndarray,
        element_routes: np.ndarray | None = None,
    ) -> np.ndarray:
        out = self.model.score_goals(
            self._t(np.asarray(stage, dtype=np.int64).reshape(1)),
            self._t(goals),
            self._t(goal_mask),
            self._t(element_features),
            self._t(polyline_mask),
            self._t(target_context),
            self._t(prefixes),
            self._t(prefix_mask),
            None if element_routes is None else self._t(element_routes),
        )
        return self._np(out)

    @torch.no_grad()
    def context_keys(self, stage: np.ndarray, element_features: np.ndarray) -> np.ndarray:
        st = self._t(np.asarray(stage, dtype=np.int64).reshape(1))
        return self._np(self.model.context_keys(st, self._t(element_features)))

    @torch.no_grad()
    def goal_context(
        self, stage: np.ndarray, goals: np.ndarray, keys: np.ndarray, polyline_mask: np.ndarray
    ) -> np.ndarray:
        st = self._t(np.asarray(stage, dtype=np.int64).reshape(1))
        out = self.model.context_of_keys(st, self._t(goals), self._t(keys), self._t(polyline_mask))
        return self._np(out)

    @torch.no_grad()
    def score_context(
        self,
        stage: np.ndarray,
        goals: np.ndarray,
        goal_mask: np.ndarray,
        context: np.ndarray,
        target_context: np.ndarray,
        prefixes: np.ndarray,
        prefix_mask: np.ndarray,
        element_features: np.ndarray | None = None,
        element_mask: np.ndarray | None = None,
        element_routes: np.ndarray | None = None,
    ) -> np.ndarray:
        st = self._t(np.asarray(stage, dtype=np.int64).reshape(1))
        args = (self._t(goals), self._t(goal_mask), self._t(context), self._t(target_context))
        elements = () if element_features is None else (self._t(element_features), self._t(element_mask))
        routes = () if element_routes is None else (self._t(element_routes),)
        out = self.model.score_context(st, *args, self._t(prefixes), self._t(prefix_mask), *elements, *routes)
        return self._np(out)

    @property
    def context_reads_elements(self) -> bool:
        return self.model.route is not None

    @property
    def reads_routes(self) -> bool:
        return self.model.route is not None and self.model.route.lane is not None

    @torch.no_grad()
    def complete(
        self,
        goal_sets: np.ndarray,
        element_features: np.ndarray,
        polyline_mask: np.ndarray,
        target_context: np.ndarray,
    ) -> np.ndarray:
        out = self.model.complete(
            self._t(goal_sets), self._t(element_features), self._t(polyline_mask), self._t(target_context)
        )
        return self._np(out)
