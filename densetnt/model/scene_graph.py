"""The scene-shared global graph: per branch, self-attention over polylines with relative-pose features
(:mod:`densetnt.model.relative`), so a polyline's output does not depend on the frame and one pass serves every
target of a scene."""

from __future__ import annotations

import torch
from torch import nn

from densetnt.model.attention import merge_heads, split_heads
from densetnt.model.branch import BranchLayerNorm, BranchLinear
from densetnt.model.relative import NUM_PAIR_FEATURES, RADIUS_FLOOR, pair_attention, radius_bias


def map_only_bias(agent: torch.Tensor, bias: torch.Tensor | None) -> torch.Tensor:
    """``bias`` (B, P, P + 1) from :func:`~densetnt.model.relative.radius_bias` (None: zeros) with every map
    query's logits of agent keys at RADIUS_FLOOR, so a map polyline's output depends on the map alone; agent
    (B, P) float is 1 for an agent polyline. The sentinel key (last) is left as it is."""
    cross = (1.0 - agent).unsqueeze(-1) * agent.unsqueeze(-2) * RADIUS_FLOOR  # (B, P, P)
    cross = torch.cat([cross, torch.zeros_like(cross[..., :1])], -1)  # (B, P, P + 1)
    return cross if bias is None else (bias + cross).clamp(min=RADIUS_FLOOR)


class RelativeGlobalGraph(nn.Module):
    """S branches of y_s = LayerNorm_s(x + Attention_s(x, poses)), computed together.

    x (B, P, H) polyline features shared by the branches, poses (B, P, 4), polyline_mask (B, P) -> (B, S, P, H);
    keys farther than ``radius_m`` (0: none) and padded polylines are nobody's keys; padded rows are zero. With
    ``agent`` (B, P) float (1: an agent polyline), map polylines attend to map polylines only (:func:`map_only_bias`).
    """

    def __init__(self, branches: int, hidden_size: int, heads: int, coord_scale: float, radius_m: float) -> None:
        super().__init__()
        self.heads, self.coord_scale, self.radius_m = heads, coord_scale, radius_m
        self.qkv = BranchLinear(branches, hidden_size, 3 * hidden_size)
        self.rel_query = BranchLinear(branches, hidden_size, heads * NUM_PAIR_FEATURES, bias=False)
        self.rel_out = BranchLinear(branches, heads * NUM_PAIR_FEATURES, hidden_size, bias=False)
        self.norm = BranchLayerNorm(branches, hidden_size)

    def forward(
        self,
        x: torch.Tensor,
        poses: torch.Tensor,
        polyline_mask: torch.Tensor,
        agent: torch.Tensor | None = None,
        queries: int | None = None,
    ) -> torch.Tensor:
        """``queries``: only the first that many polylines are queries (every polyline stays a key), so the result
        is (B, S, queries, H), equal to those rows of the whole; ``agent`` must then be None (the queries are
        agents, whose keys are every polyline)."""
        n = x.shape[1] if queries is None else queries
        xy = poses[..., :2]
        mask = radius_bias(xy[:, :n], xy, self.radius_m)  # (B, n, P + 1) or None
        if agent is not None:
            mask = map_only_bias(agent, mask)
        q, k, v = (split_heads(t, self.heads).flatten(1, 2) for t in self.qkv.every_shared(x).chunk(3, dim=-1))
        u = self.rel_query.every_shared(x[:, :n]).unflatten(-1, (self.heads, NUM_PAIR_FEATURES))  # (B, S, n, nh, 5)
        u = u.transpose(2, 3).flatten(1, 2)  # (B, S nh, n, 5)
        q, qp = q[:, :, :n], poses[:, :n]
        att, att_rel = pair_attention(q, k, v, u, poses, polyline_mask, mask, self.coord_scale, qp)
        s = att.shape[1] // self.heads
        att = merge_heads(att.unflatten(1, (s, self.heads)))  # (B, S, n, H)
        att_rel = merge_heads(att_rel.unflatten(1, (s, self.heads)))  # (B, S, n, nh 5)
        y = self.norm.every(x[:, :n].unsqueeze(1) + att + self.rel_out.every(att_rel))
        return y * polyline_mask[:, None, :n, None].to(y.dtype)
