"""DenseTNT: the encoder, the dense goal scorer and the completer behind the three graph calls of
:mod:`densetnt_rt.backend`, plus the teacher-forced training forward that uses exactly those calls."""

from __future__ import annotations

import torch
from torch import nn

from densetnt.model.completer import Completer
from densetnt.model.config import ModelConfig
from densetnt.model.global_graph import GlobalGraph
from densetnt.model.goal_context import SharedGoalContext
from densetnt.model.goal_encoder import GoalEncoder
from densetnt.model.goal_scorer import GoalScorer
from densetnt.model.route import GoalRoute, element_targets
from densetnt.model.scene_graph import RelativeGlobalGraph
from densetnt.model.subgraph import SubGraph
from densetnt_rt.vectorise import features as F


def agent_polylines(vectors: torch.Tensor, vector_mask: torch.Tensor) -> torch.Tensor:
    """(B, P) bool: the polylines whose real vectors are of kind agent (torch twin of
    :func:`densetnt_rt.vectorise.features.agent_polylines`)."""
    return ((vectors[..., F.KIND] > 0.5) & vector_mask).any(dim=-1)


class DenseTNT(nn.Module):
    """Shapes: B targets, P polylines, V vectors, F features, S = 3 branches, H hidden, G candidates, M prefixes,
    C = 2 slots, Z goal sets, T future steps, E element columns (H, or H + 4 with the scene encoder; see
    :mod:`densetnt_rt.backend`)."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        c, s, h = config, config.num_stages, config.hidden_size
        self.config = config
        self.subgraph = SubGraph(c.num_features, h, c.subgraph_depth, c.subgraph_heads, c.coord_scale)
        self.scene = c.encoder == "scene"
        self.map_only = c.map_context == "map"
        self.global_graph: nn.Module = (
            RelativeGlobalGraph(s, h, c.global_heads, c.coord_scale, c.global_radius_m)
            if self.scene
            else GlobalGraph(s, h, c.global_heads)
        )
        self.goal_encoder = GoalEncoder(s, h, c.goal_heads, c.coord_scale, self.scene, c.goal_radius_m)
        self.goal_context = (
            SharedGoalContext(s, h, c.goal_heads, c.coord_scale, c.goal_radius_m, c.goal_bump)
            if c.goal_context == "shared"
            else None
        )
        self.route = GoalRoute(s, h, c.coord_scale, lanes=c.goal_route == "lane") if c.goal_route != "none" else None
        self.scorer = GoalScorer(
            s, c.num_slots, h, c.coord_scale, target_mlp=c.goal_target == "mlp", route=self.route is not None
        )
        self.completer = Completer(s, h, c.horizon_steps, c.future_steps, c.coord_scale)
        slot_stage = torch.arange(c.num_slots)[None, :] < torch.arange(s)[:, None]  # (S, C) slot c feeds stage s
        self.register_buffer("slot_used", slot_stage, persistent=False)

    def encode(
        self,
        vectors: torch.Tensor,
        vector_mask: torch.Tensor,
        polyline_mask: torch.Tensor,
        poses: torch.Tensor | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """-> element_features (B, S, P, E), target_context (B, S, H) (branch s's feature of polyline 0).

        poses (B, P, 4): read by the scene encoder only. Its features do not depend on the frame of the poses (only
        relative poses enter); its element features end with the poses as given (:meth:`lift`), so a caller that
        encoded in another frame swaps in the target-frame poses."""
        x = self.subgraph(vectors, vector_mask & polyline_mask.unsqueeze(-1))  # (B, P, H)
        if not self.scene:
            elements = self.global_graph(x, polyline_mask)  # (B, S, P, H)
            return elements, elements[:, :, 0]
        if poses is None:
            raise ValueError("the scene encoder needs the polyline poses")
        agent = agent_polylines(vectors, vector_mask).to(x.dtype) if self.map_only else None
        elements = self.global_graph(x, poses, polyline_mask, agent)
        return self.lift(elements, poses), elements[:, :, 0]

    def encode_map(
        self, vectors: torch.Tensor, vector_mask: torch.Tensor, polyline_mask: torch.Tensor, poses: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """A ``map_context: map`` model's map polylines alone (no agent among them) -> their sub-graph features
        (B, P, H) (what :meth:`encode_agents` reads as keys) and element features (B, S, P, E), equal to the map
        rows of :meth:`encode` on any row that holds them with their neighbours (map rows see no agent)."""
        self._map_only()
        x = self.subgraph(vectors, vector_mask & polyline_mask.unsqueeze(-1))  # (B, P, H)
        elements = self.global_graph(x, poses, polyline_mask)  # (B, S, P, H)
        return x, self.lift(elements, poses)

    def encode_agents(
        self,
        vectors: torch.Tensor,
        vector_mask: torch.Tensor,
        polyline_mask: torch.Tensor,
        poses: torch.Tensor,
        map_features: torch.Tensor,
        map_poses: torch.Tensor,
        map_mask: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """A ``map_context: map`` model's agent rows given the map's sub-graph features: vectors (B, A, V, F),
        vector_mask (B, A, V), polyline_mask (B, A), poses (B, A, 4) of the agents (the target first),
        map_features (B, N, H) from :meth:`encode_map`, map_poses (B, N, 4) in the agents' frame, map_mask (B, N)
        -> element features (B, S, A, E) and target_context (B, S, H), equal to the agent rows of :meth:`encode`
        on the row [agents, map]."""
        self._map_only()
        a = vectors.shape[1]
        xa = self.subgraph(vectors, vector_mask & polyline_mask.unsqueeze(-1))  # (B, A, H)
        x, mask = torch.cat([xa, map_features], 1), torch.cat([polyline_mask, map_mask], 1)
        elements = self.global_graph(x, torch.cat([poses, map_poses], 1), mask, queries=a)  # (B, S, A, H)
        return self.lift(elements, poses), elements[:, :, 0]

    def _map_only(self) -> None:
        if not self.map_only:
            raise ValueError("encoding the map apart needs model.map_context: map")

    def context_mask(self, vectors: torch.Tensor, vector_mask: torch.Tensor, polyline_mask: torch.Tensor):
        """(B, P) bool: the elements a goal cell's context reads: every real one, or (``map_context: map``) the
        real map ones."""
        if not self.map_only:
            return polyline_mask
        return polyline_mask & ~agent_polylines(vectors, vector_mask)

    def lift(self, elements: torch.Tensor, poses: torch.Tensor) -> torch.Tensor:
        """Element features as the scorer and completer read them: (B, S, P, H) and poses (B, P, 4) in the target
        frame -> (B, S, P, E) (the scene encoder appends each element's pose; the target encoder's are as is)."""
        if not self.scene:
            return elements
        return torch.cat([elements, poses.unsqueeze(1).expand(-1, elements.shape[1], -1, -1)], dim=-1)

    def score_goals(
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
        """-> log_probs (B, M, G); element_features (B, P, E) and target_context (B, H) of branch ``stage``;
        element_routes (B, P, R): a ``goal_route: lane`` model's lane route features."""
        if self.goal_context is None:
            f, a = self.goal_encoder.select(stage, goals, element_features, polyline_mask)  # (B, G, H) each
            return self.scorer(stage, f, a, goal_mask, target_context, prefixes, prefix_mask)
        context = self.goal_context_of(stage, goals, element_features, polyline_mask)
        return self.score_context(
            stage,
            goals,
            goal_mask,
            context,
            target_context,
            prefixes,
            prefix_mask,
            element_features,
            polyline_mask,
            element_routes,
        )

    def goal_context_of(
        self, stage: torch.Tensor, goals: torch.Tensor, element_features: torch.Tensor, polyline_mask: torch.Tensor
    ) -> torch.Tensor:
        """-> (B, G, H) the shared goal context (``goal_context: shared``) of goals (B, G, 2) in any frame, the
        elements' poses (B, P, E) in the same one: no target enters it."""
        return self._shared().select(stage, goals, element_features, polyline_mask)

    def context_keys(self, stage: torch.Tensor, element_features: torch.Tensor) -> torch.Tensor:
        """-> (B, P, K) what each element gives the shared goal context (``goal_context: shared``), from its
        feature and pose (B, P, E) alone: computed once per scene and stage, read by :meth:`context_of_keys`."""
        return self._shared().keys(stage, element_features)

    def context_of_keys(
        self, stage: torch.Tensor, goals: torch.Tensor, keys: torch.Tensor, polyline_mask: torch.Tensor
    ) -> torch.Tensor:
        """-> (B, G, H) the shared goal context of goals (B, G, 2) from the elements' :meth:`context_keys`
        (B, P, K) in the same frame; equal to :meth:`goal_context_of`."""
        return self._shared().attend(stage, goals, keys, polyline_mask)

    def _shared(self) -> SharedGoalContext:
        if self.goal_context is None:
            raise ValueError("the shared goal context needs model.goal_context: shared")
        return self.goal_context

    def score_context(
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
        """-> log_probs (B, M, G) from the goals in the target frame and their shared context (B, G, H).
        element_features (B, P, E) of branch ``stage`` (poses in the target frame) and element_mask (B, P) the
        real map elements: read by a ``goal_route`` model only; element_routes (B, P, R) by a ``lane`` one."""
        f = self.goal_encoder.features(stage, goals)
        route = None
        if self.route is not None:
            if element_features is None or element_mask is None:
                raise ValueError("a goal_route model scores goals from its target's elements too")
            route = self.route.feature(stage, goals, element_features, element_mask, target_context, element_routes)
        return self.scorer(stage, f, context, goal_mask, target_context, prefixes, prefix_mask, route)

    def complete(
        self,
        goal_sets: torch.Tensor,
        element_features: torch.Tensor,
        polyline_mask: torch.Tensor,
        target_context: torch.Tensor,
    ) -> torch.Tensor:
        """-> trajectories (B, Z, T, 2) in the target frame."""
        f, a = self.goal_encoder.every(goal_sets.transpose(1, 2), element_features, polyline_mask)  # (B, S, Z, H)
        return self.completer(goal_sets, f, a, target_context)

    def forward(
        self,
        vectors: torch.Tensor,
        vector_mask: torch.Tensor,
        polyline_mask: torch.Tensor,
        goals: torch.Tensor,
        goal_mask: torch.Tensor,
        true_goals: torch.Tensor,
        true_goal_valid: torch.Tensor,
        poses: torch.Tensor | None = None,
        routes: torch.Tensor | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Teacher-forced training pass: stage s is conditioned on the true positions of the earlier horizons,
        the completer on the true positions of all three.

        true_goals: (B, S, 2) true positions at the horizons (gaps already filled); true_goal_valid: (B, S) bool;
        poses: (B, P, 4) in the target frame; routes (B, P, R): a ``goal_route: lane`` model's lane route
        features. Returns log_probs (B, S, G) and trajectories (B, T, 2); a
        ``goal_route`` model also (B, S) the cross-entropy of each horizon's element distribution against the
        elements around the true goal (:func:`~densetnt.model.route.element_targets`).
        """
        elements, context = self.encode(vectors, vector_mask, polyline_mask, poses)
        goal_pmask = self.context_mask(vectors, vector_mask, polyline_mask)
        slots = self.config.num_slots
        prefixes = true_goals[:, None, :slots]  # (B, 1, C, 2)
        stages = []
        for s in range(self.config.num_stages):
            stage = torch.full((1,), s, dtype=torch.long, device=vectors.device)
            prefix_mask = (true_goal_valid[:, :slots] & self.slot_used[s]).unsqueeze(1)  # (B, 1, C)
            lp = self.score_goals(
                stage, goals, goal_mask, elements[:, s], goal_pmask, context[:, s], prefixes, prefix_mask, routes
            )
            stages.append(lp[:, 0])
        traj = self.complete(true_goals.unsqueeze(1), elements, polyline_mask, context)  # (B, 1, T, 2)
        if self.route is None:
            return torch.stack(stages, dim=1), traj[:, 0]
        nll = self.route_nll(elements, goal_pmask, context, true_goals, routes)
        return torch.stack(stages, dim=1), traj[:, 0], nll

    def route_nll(
        self,
        elements: torch.Tensor,
        element_mask: torch.Tensor,
        context: torch.Tensor,
        true_goals: torch.Tensor,
        routes: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """elements (B, S, P, E), element_mask (B, P), context (B, S, H), true_goals (B, S, 2), routes (B, P, R)
        (a ``lane`` model's) -> (B, S) the cross-entropy of each horizon's element distribution against the
        kernel around its true goal."""
        assert self.route is not None
        h = self.config.hidden_size
        target = element_targets(true_goals, elements[:, 0, :, h : h + 2], element_mask)  # (B, S, P)
        out = []
        for s in range(self.config.num_stages):
            stage = torch.full((1,), s, dtype=torch.long, device=elements.device)
            lp = self.route.element_log_probs(stage, elements[:, s], element_mask, context[:, s], routes)  # (B, P)
            out.append(-(target[:, s] * lp).sum(-1))
        return torch.stack(out, 1)
