"""The polyline sub-graph shared by the three branches (VectorNet): vectors of one polyline -> one feature."""

from __future__ import annotations

import torch
from torch import nn

from densetnt.model.attention import SelfAttention
from densetnt.model.layers import MLP, masked_max_pool
from densetnt_rt.vectorise import features as F


def feature_scale(num_features: int, coord_scale: float) -> torch.Tensor:
    """(F,) float32 multiplier of the vector features: metres and m/s scaled by ``coord_scale``, rest kept."""
    scale = torch.ones(num_features)
    if num_features == F.NUM_FEATURES:
        for cols in (F.START, F.END, F.VEL, F.SIZE):
            scale[cols] = coord_scale
    return scale


class SubGraph(nn.Module):
    """Two MLPs, then ``depth`` blocks x <- LayerNorm(x + ReLU(SelfAttention(x))), then a masked max-pool.

    vectors (B, P, V, F), vector_mask (B, P, V) -> (B, P, H). A padded vector or an all-padding polyline never
    changes a real polyline's feature; an all-padding polyline's feature is zero.
    """

    def __init__(self, num_features: int, hidden_size: int, depth: int, heads: int, coord_scale: float) -> None:
        super().__init__()
        self.register_buffer("scale", feature_scale(num_features, coord_scale), persistent=False)
        self.mlp0 = MLP(num_features, hidden_size)
        self.mlp1 = MLP(hidden_size, hidden_size)
        self.attn = nn.ModuleList(SelfAttention(hidden_size, heads) for _ in range(depth))
        self.norms = nn.ModuleList(nn.LayerNorm(hidden_size) for _ in range(depth))

    def forward(self, vectors: torch.Tensor, vector_mask: torch.Tensor) -> torch.Tensor:
        x = self.mlp1(self.mlp0(vectors * self.scale))  # (B, P, V, H)
        for attn, norm in zip(self.attn, self.norms):
            x = norm(x + torch.relu(attn(x, vector_mask)))
        return masked_max_pool(x, vector_mask)  # (B, P, H)
