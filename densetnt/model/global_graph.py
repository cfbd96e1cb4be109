"""Per-branch global interaction graph: self-attention over the polyline features of one target."""

from __future__ import annotations

import torch
from torch import nn

from densetnt.model.attention import masked_attention, merge_heads, split_heads
from densetnt.model.branch import BranchLayerNorm, BranchLinear


class GlobalGraph(nn.Module):
    """S branches of y_s = LayerNorm_s(x + Attention_s(x)), computed together.

    x (B, P, H) polyline features shared by the branches, polyline_mask (B, P) -> (B, S, P, H); padded
    polylines are keys of no one and their own rows are zero.
    """

    def __init__(self, branches: int, hidden_size: int, heads: int) -> None:
        super().__init__()
        self.heads = heads
        self.qkv = BranchLinear(branches, hidden_size, 3 * hidden_size)
        self.norm = BranchLayerNorm(branches, hidden_size)

    def forward(self, x: torch.Tensor, polyline_mask: torch.Tensor) -> torch.Tensor:
        q, k, v = (split_heads(t, self.heads) for t in self.qkv.every_shared(x).chunk(3, dim=-1))  # (B, S, nh, P, hs)
        # the mask folded into q k^T: no pass over the (P, P) scores, and the export's fused attention applies
        att = merge_heads(masked_attention(q, k, v, polyline_mask[:, None, None, :], fold_mask=True))  # (B, S, P, H)
        y = self.norm.every(x.unsqueeze(1) + att)  # (B, S, P, H)
        return y * polyline_mask[:, None, :, None].to(y.dtype)
