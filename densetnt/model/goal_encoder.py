"""Per-branch goal features: a 2-layer MLP of the goal's xy, and attention from the goal to the map elements."""

from __future__ import annotations

import torch
from torch import nn

from densetnt.model.attention import masked_attention, merge_heads, split_heads
from densetnt.model.branch import BranchLinear, BranchMLP
from densetnt.model.relative import NUM_GOAL_FEATURES, goal_attention, radius_bias

POSE_SIZE = 4  # x, y, cos, sin of an element in the target frame (the scene encoder's elements carry it last)


class GoalEncoder(nn.Module):
    """F = MLP(MLP(xy * coord_scale)); A = softmax(F W_Q (L W_K)^T / sqrt(d)) L W_V over the real elements L.

    Used by the scorer (one branch, picked by ``stage``) and by the completer (goal s of a set in branch s).
    ``relative`` (the scene encoder): each element is its frame-free feature followed by its pose in the target
    frame (H + 4 columns); the pose enters the keys and values, the goal-to-element offset and distance enter
    the logits and the output (:func:`~densetnt.model.relative.goal_attention`), and elements farther than
    ``radius_m`` from the goal (0: none) are not attended to.
    """

    def __init__(
        self,
        branches: int,
        hidden_size: int,
        heads: int,
        coord_scale: float,
        relative: bool = False,
        radius_m: float = 0.0,
    ) -> None:
        super().__init__()
        self.heads, self.hidden_size = heads, hidden_size
        self.coord_scale, self.relative, self.radius_m = coord_scale, relative, radius_m
        self.mlp0 = BranchMLP(branches, 2, hidden_size, norm=False)
        self.mlp1 = BranchMLP(branches, hidden_size, hidden_size)
        self.q = BranchLinear(branches, hidden_size, hidden_size)
        self.kv = BranchLinear(branches, hidden_size, 2 * hidden_size)
        if relative:
            self.pose_kv = BranchLinear(branches, POSE_SIZE, 2 * hidden_size, bias=False)
            self.rel_query = BranchLinear(branches, hidden_size, heads * NUM_GOAL_FEATURES, bias=False)
            self.rel_out = BranchLinear(branches, heads * NUM_GOAL_FEATURES, hidden_size, bias=False)
            scale = torch.tensor([coord_scale, coord_scale, 1.0, 1.0])
            self.register_buffer("pose_scale", scale, persistent=False)

    def features(self, stage: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
        """goals (B, G, 2) -> F (B, G, H) of branch ``stage``: the goal's own feature, no attention."""
        return self.mlp1.select(self.mlp0.select(goals * self.coord_scale, stage), stage)

    def select(
        self, stage: torch.Tensor, goals: torch.Tensor, elements: torch.Tensor, polyline_mask: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """goals (B, G, 2), elements (B, P, E) of branch ``stage``, polyline_mask (B, P) -> F, A: (B, G, H)."""
        f = self.features(stage, goals)  # (B, G, H)
        q = split_heads(self.q.select(f, stage), self.heads)  # (B, nh, G, hs)
        if not self.relative:
            k, v = (split_heads(t, self.heads) for t in self.kv.select(elements, stage).chunk(2, dim=-1))
            a = masked_attention(q, k, v, polyline_mask[:, None, :], fold_mask=True)  # (B, nh, G, hs)
            return f, merge_heads(a)
        e, pose = elements[..., : self.hidden_size], elements[..., self.hidden_size :]
        kv = self.kv.select(e, stage) + self.pose_kv.select(pose * self.pose_scale, stage)
        k, v = (split_heads(t, self.heads) for t in kv.chunk(2, dim=-1))  # (B, nh, P, hs)
        u = split_heads(self.rel_query.select(f, stage), self.heads)  # (B, nh, G, 3)
        mask = radius_bias(goals, pose[..., :2], self.radius_m)
        a, a_rel = goal_attention(q, k, v, u, goals, pose, polyline_mask, mask, self.coord_scale)
        return f, merge_heads(a) + self.rel_out.select(merge_heads(a_rel), stage)

    def every(
        self, goals: torch.Tensor, elements: torch.Tensor, polyline_mask: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """goals (B, S, Z, 2) (slice s in branch s), elements (B, S, P, E), polyline_mask (B, P) -> (B, S, Z, H)."""
        f = self.mlp1.every(self.mlp0.every(goals * self.coord_scale))  # (B, S, Z, H)
        q = split_heads(self.q.every(f), self.heads)  # (B, S, nh, Z, hs)
        if not self.relative:
            k, v = (split_heads(t, self.heads) for t in self.kv.every(elements).chunk(2, dim=-1))
            a = masked_attention(q, k, v, polyline_mask[:, None, None, :])  # (B, S, nh, Z, hs): Z << P
            return f, merge_heads(a)
        b, s = goals.shape[:2]
        e, pose = elements[..., : self.hidden_size], elements[..., self.hidden_size :]
        kv = self.kv.every(e) + self.pose_kv.every(pose * self.pose_scale)  # (B, S, P, 2H)
        k, v = (split_heads(t, self.heads).flatten(0, 1) for t in kv.chunk(2, dim=-1))  # (B S, nh, P, hs)
        g, pose_s = goals.flatten(0, 1), pose.flatten(0, 1)  # (B S, Z, 2), (B S, P, 4)
        valid = polyline_mask[:, None, :].expand(b, s, -1).flatten(0, 1)  # (B S, P)
        u = split_heads(self.rel_query.every(f), self.heads).flatten(0, 1)  # (B S, nh, Z, 3)
        mask = radius_bias(g, pose_s[..., :2], self.radius_m)
        a, a_rel = goal_attention(q.flatten(0, 1), k, v, u, g, pose_s, valid, mask, self.coord_scale)
        a, a_rel = merge_heads(a.unflatten(0, (b, s))), merge_heads(a_rel.unflatten(0, (b, s)))
        return f, a + self.rel_out.every(a_rel)
