"""Per-branch goal features: a 2-layer MLP of the goal's xy, and attention from the goal to the map elements."""

from __future__ import annotations

import torch
from torch import nn

from densetnt.model.attention import masked_attention, merge_heads, split_heads
from densetnt.model.branch import BranchLinear, BranchMLP


class GoalEncoder(nn.Module):
    """F = MLP(MLP(xy * coord_scale)); A = softmax(F W_Q (L W_K)^T / sqrt(d)) L W_V over the real elements L.

    Used by the scorer (one branch, picked by ``stage``) and by the completer (goal s of a set in branch s).
    """

    def __init__(self, branches: int, hidden_size: int, heads: int, coord_scale: float) -> None:
        super().__init__()
        self.heads = heads
        self.coord_scale = coord_scale
        self.mlp0 = BranchMLP(branches, 2, hidden_size, norm=False)
        self.mlp1 = BranchMLP(branches, hidden_size, hidden_size)
        self.q = BranchLinear(branches, hidden_size, hidden_size)
        self.kv = BranchLinear(branches, hidden_size, 2 * hidden_size)

    def select(
        self, stage: torch.Tensor, goals: torch.Tensor, elements: torch.Tensor, polyline_mask: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """goals (B, G, 2), elements (B, P, H) of branch ``stage``, polyline_mask (B, P) -> F, A: (B, G, H)."""
        f = self.mlp1.select(self.mlp0.select(goals * self.coord_scale, stage), stage)  # (B, G, H)
        q = split_heads(self.q.select(f, stage), self.heads)  # (B, nh, G, hs)
        k, v = (split_heads(t, self.heads) for t in self.kv.select(elements, stage).chunk(2, dim=-1))
        a = masked_attention(q, k, v, polyline_mask[:, None, :], fold_mask=True)  # (B, nh, G, hs)
        return f, merge_heads(a)

    def every(
        self, goals: torch.Tensor, elements: torch.Tensor, polyline_mask: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """goals (B, S, Z, 2) (slice s in branch s), elements (B, S, P, H), polyline_mask (B, P) -> (B, S, Z, H)."""
        f = self.mlp1.every(self.mlp0.every(goals * self.coord_scale))  # (B, S, Z, H)
        q = split_heads(self.q.every(f), self.heads)  # (B, S, nh, Z, hs)
        k, v = (split_heads(t, self.heads) for t in self.kv.every(elements).chunk(2, dim=-1))
        a = masked_attention(q, k, v, polyline_mask[:, None, None, :])  # (B, S, nh, Z, hs): Z << P, bias is cheaper
        return f, merge_heads(a)
