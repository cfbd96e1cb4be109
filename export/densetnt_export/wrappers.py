"""One ``nn.Module`` per exported graph, with the explicit, named tensor arguments of :mod:`densetnt_rt.backend`.

The argument names are the ONNX graph's input names (see :mod:`densetnt_export.signature`); each wrapper only
forwards to the corresponding call of :class:`~densetnt.model.DenseTNT`, so the exported graph computes exactly
what the torch backend computes.
"""

from __future__ import annotations

import torch
from torch import nn

from densetnt.model import DenseTNT


class EncoderGraph(nn.Module):
    """vectors (B, P, V, F) float32, vector_mask (B, P, V) bool, polyline_mask (B, P) bool
    -> element_features (B, S, P, E), target_context (B, S, H). The target-frame model reads no poses."""

    def __init__(self, model: DenseTNT) -> None:
        super().__init__()
        self.model = model

    def forward(
        self, vectors: torch.Tensor, vector_mask: torch.Tensor, polyline_mask: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        element_features, target_context = self.model.encode(vectors, vector_mask, polyline_mask)
        return element_features, target_context


class SceneEncoderGraph(nn.Module):
    """vectors (B, P, V, F) float32 in polyline frames, vector_mask (B, P, V) bool, polyline_mask (B, P) bool,
    poses (B, P, 4) float32 -> element_features (B, S, P, H + 4), target_context (B, S, H)."""

    def __init__(self, model: DenseTNT) -> None:
        super().__init__()
        self.model = model

    def forward(
        self, vectors: torch.Tensor, vector_mask: torch.Tensor, polyline_mask: torch.Tensor, poses: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        element_features, target_context = self.model.encode(vectors, vector_mask, polyline_mask, poses)
        return element_features, target_context


class GoalScorerGraph(nn.Module):
    """stage (1,) int64, goals (B, G, 2), goal_mask (B, G), element_features (B, P, E), polyline_mask (B, P),
    target_context (B, H), prefixes (B, M, C, 2), prefix_mask (B, M, C) [, element_routes (B, P, R): a
    ``goal_route: lane`` model's] -> log_probs (B, M, G)."""

    def __init__(self, model: DenseTNT) -> None:
        super().__init__()
        self.model = model

    def forward(
        self,
        stage: torch.Tensor,
        goals: torch.Tensor,
        goal_mask: torch.Tensor,
        element_features: torch.Tensor,
        polyline_mask: torch.Tensor,
        target_context: torch.Tensor,
        prefixes: torch.Tensor,
        prefix_mask: torch.Tensor,
        element_routes: torch.Tensor | None = None,
    ) -> torch.Tensor:
        return self.model.score_goals(
            stage,
            goals,
            goal_mask,
            element_features,
            polyline_mask,
            target_context,
            prefixes,
            prefix_mask,
            element_routes,
        )


class CompleterGraph(nn.Module):
    """goal_sets (B, Z, S, 2), element_features (B, S, P, E), polyline_mask (B, P), target_context (B, S, H)
    -> trajectories (B, Z, T, 2)."""

    def __init__(self, model: DenseTNT) -> None:
        super().__init__()
        self.model = model

    def forward(
        self,
        goal_sets: torch.Tensor,
        element_features: torch.Tensor,
        polyline_mask: torch.Tensor,
        target_context: torch.Tensor,
    ) -> torch.Tensor:
        return self.model.complete(goal_sets, element_features, polyline_mask, target_context)


class ContextKeysGraph(nn.Module):
    """stage (1,), element_features (B, P, E) -> keys (B, P, K)."""

    def __init__(self, model: DenseTNT) -> None:
        super().__init__()
        self.model = model

    def forward(self, stage: torch.Tensor, element_features: torch.Tensor) -> torch.Tensor:
        return self.model.context_keys(stage, element_features)


class GoalContextGraph(nn.Module):
    """stage (1,), goals (B, G, 2), keys (B, P, K), polyline_mask (B, P) -> context (B, G, H)."""

    def __init__(self, model: DenseTNT) -> None:
        super().__init__()
        self.model = model

    def forward(
        self, stage: torch.Tensor, goals: torch.Tensor, keys: torch.Tensor, polyline_mask: torch.Tensor
    ) -> torch.Tensor:
        return self.model.context_of_keys(stage, goals, keys, polyline_mask)


class ContextScorerGraph(nn.Module):
    """stage (1,), goals (B, G, 2), goal_mask (B, G), context (B, G, H), target_context (B, H),
    prefixes (B, M, C, 2), prefix_mask (B, M, C) [, element_features (B, P, E), element_mask (B, P): a
    ``goal_route`` model's; element_routes (B, P, R): a ``lane`` one's] -> log_probs (B, M, G)."""

    def __init__(self, model: DenseTNT) -> None:
        super().__init__()
        self.model = model

    def forward(
        self,
        stage: torch.Tensor,
        goals: torch.Tensor,
        goal_mask: torch.Tensor,
        context: torch.Tensor,
        target_context: torch.Tensor,
        prefixes: torch.Tensor,
        prefix_mask: torch.Tensor,
        element_features: torch.Tensor | None = None,
        element_mask: torch.Tensor | None = None,
        element_routes: torch.Tensor | None = None,
    ) -> torch.Tensor:
        return self.model.score_context(
            stage,
            goals,
            goal_mask,
            context,
            target_context,
            prefixes,
            prefix_mask,
            element_features,
            element_mask,
            element_routes,
        )


class MapEncoderGraph(nn.Module):
    """vectors (B, P, V, F), vector_mask (B, P, V), polyline_mask (B, P), poses (B, P, 4) of map polylines
    -> map_features (B, P, H), element_features (B, S, P, H + 4)."""

    def __init__(self, model: DenseTNT) -> None:
        super().__init__()
        self.model = model

    def forward(
        self, vectors: torch.Tensor, vector_mask: torch.Tensor, polyline_mask: torch.Tensor, poses: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        return self.model.encode_map(vectors, vector_mask, polyline_mask, poses)


class AgentEncoderGraph(nn.Module):
    """vectors (B, P, V, F), vector_mask (B, P, V), polyline_mask (B, P), poses (B, P, 4) of agents, map_features
    (B, N, H), map_poses (B, N, 4), map_mask (B, N) -> element_features (B, S, P, H + 4), target_context (B, S, H)."""

    def __init__(self, model: DenseTNT) -> None:
        super().__init__()
        self.model = model

    def forward(
        self,
        vectors: torch.Tensor,
        vector_mask: torch.Tensor,
        polyline_mask: torch.Tensor,
        poses: torch.Tensor,
        map_features: torch.Tensor,
        map_poses: torch.Tensor,
        map_mask: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        return self.model.encode_agents(vectors, vector_mask, polyline_mask, poses, map_features, map_poses, map_mask)


def graph_modules(model: DenseTNT) -> dict[str, nn.Module]:
    """The wrappers of ``model`` (in eval mode), keyed by graph name: three, six with the shared goal context."""
    model.eval()
    encoder = SceneEncoderGraph(model) if model.config.encoder == "scene" else EncoderGraph(model)
    mods: dict[str, nn.Module] = {"encoder": encoder, "goal_scorer": GoalScorerGraph(model)}
    mods["completer"] = CompleterGraph(model)
    if model.goal_context is not None:
        mods |= {"context_keys": ContextKeysGraph(model), "goal_context": GoalContextGraph(model)}
        mods["context_scorer"] = ContextScorerGraph(model)
    if model.map_only:
        mods |= {"map_encoder": MapEncoderGraph(model), "agent_encoder": AgentEncoderGraph(model)}
    return mods
