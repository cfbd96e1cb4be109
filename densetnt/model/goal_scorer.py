"""Per-branch dense goal scorer, auto-regressively conditioned on prefix goals at no per-prefix goal cost.

score(goal i | prefix m) = w2 . ReLU(W_f F_i + W_a A_i + W_c c + b1 + W_p E_m) + b2, the 2-layer MLP over
[goal feature F_i, goal-to-map attention A_i, target context c, prefix embedding E_m]. Its first layer is
linear, so the goal part (B, G, H) is computed once per call and the prefix part (B, M, H) is added inside it.
With ``target_mlp`` (``model.goal_target: mlp``) the goal part also gets W_t ReLU(T_f F_i + T_c c + b_t), a hidden
layer of its own over the goal and the target (W_t starts at zero). With ``route`` (``model.goal_route: element``)
it also gets W_r r_i, the target's element distribution read at the goal (:mod:`densetnt.model.route`; W_r starts
at zero).
"""

from __future__ import annotations

import torch
from torch import nn

from densetnt.model.branch import BranchLinear, BranchMLP
from densetnt_rt.backend import PADDED_LOG_PROB


class GoalScorer(nn.Module):
    """(F, A) of the goals from :class:`~densetnt.model.goal_encoder.GoalEncoder` -> log_probs (B, M, G) over
    the real candidates, in the branch picked by ``stage``."""

    def __init__(
        self,
        branches: int,
        slots: int,
        hidden_size: int,
        coord_scale: float,
        target_mlp: bool = False,
        route: bool = False,
    ) -> None:
        super().__init__()
        self.coord_scale = coord_scale
        self.goal_in = BranchLinear(branches, hidden_size, hidden_size)
        self.attn_in = BranchLinear(branches, hidden_size, hidden_size, bias=False)
        self.context_in = BranchLinear(branches, hidden_size, hidden_size, bias=False)
        self.prefix_mlp = BranchMLP(branches, 3 * slots, hidden_size, norm=False)
        self.prefix_in = BranchLinear(branches, hidden_size, hidden_size, bias=False)
        self.out = BranchLinear(branches, hidden_size, 1)
        self.target_goal = TargetGoal(branches, hidden_size) if target_mlp else None
        self.route_in = BranchLinear(branches, 1, hidden_size, bias=False) if route else None
        if self.route_in is not None:
            nn.init.zeros_(self.route_in.weight)

    def prefix_features(self, prefixes: torch.Tensor, prefix_mask: torch.Tensor) -> torch.Tensor:
        """prefixes (B, M, C, 2), prefix_mask (B, M, C) -> (B, M, 3C): per slot (x, y, 1) when real, else zeros."""
        m = prefix_mask.to(prefixes.dtype).unsqueeze(-1)  # (B, M, C, 1)
        slot = torch.cat([prefixes * self.coord_scale, torch.ones_like(m)], dim=-1) * m  # (B, M, C, 3)
        return slot.flatten(-2)

    def forward(
        self,
        stage: torch.Tensor,
        f: torch.Tensor,
        a: torch.Tensor,
        goal_mask: torch.Tensor,
        target_context: torch.Tensor,
        prefixes: torch.Tensor,
        prefix_mask: torch.Tensor,
        route: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """f, a: (B, G, H); goal_mask (B, G); target_context (B, H); prefixes (B, M, C, 2); prefix_mask (B, M, C);
        route (B, G, 1) with ``route`` (:meth:`densetnt.model.route.GoalRoute.feature`)."""
        goal_part = self.goal_in.select(f, stage) + self.attn_in.select(a, stage)  # (B, G, H)
        goal_part = goal_part + self.context_in.select(target_context, stage).unsqueeze(1)
        if self.target_goal is not None:
            goal_part = goal_part + self.target_goal(stage, f, target_context)
        if self.route_in is not None:
            if route is None:
                raise ValueError("a goal_route model's scorer needs the route feature")
            goal_part = goal_part + self.route_in.select(route, stage)
        e = self.prefix_mlp.select(self.prefix_features(prefixes, prefix_mask), stage)  # (B, M, H)
        prefix_part = self.prefix_in.select(e, stage)  # (B, M, H)
        hidden = torch.relu(goal_part.unsqueeze(1) + prefix_part.unsqueeze(2))  # (B, M, G, H)
        logits = self.out.select(hidden, stage).squeeze(-1)  # (B, M, G)
        real = goal_mask.unsqueeze(1)  # (B, 1, G)
        logits = logits.masked_fill(~real, torch.finfo(logits.dtype).min)
        return torch.log_softmax(logits, dim=-1).masked_fill(~real, PADDED_LOG_PROB)


class TargetGoal(nn.Module):
    """W_t ReLU(T_f F + T_c c + b): (B, G, H) goal features F and (B, H) target contexts c -> (B, G, H), in the
    branch picked by ``stage``; W_t starts at zero, so a model warm-started without it starts unchanged."""

    def __init__(self, branches: int, hidden_size: int) -> None:
        super().__init__()
        self.goal = BranchLinear(branches, hidden_size, hidden_size)
        self.target = BranchLinear(branches, hidden_size, hidden_size, bias=False)
        self.out = BranchLinear(branches, hidden_size, hidden_size, bias=False)
        nn.init.zeros_(self.out.weight)

    def forward(self, stage: torch.Tensor, f: torch.Tensor, target_context: torch.Tensor) -> torch.Tensor:
        hidden = self.goal.select(f, stage) + self.target.select(target_context, stage).unsqueeze(1)
        return self.out.select(torch.relu(hidden), stage)
