"""Generic blocks: the MLP (Linear, LayerNorm, ReLU) and a padding-safe masked max-pool."""

from __future__ import annotations

import torch
from torch import nn


def linear_2d(layer: nn.Linear, x: torch.Tensor) -> torch.Tensor:
    """``layer(x)`` for (..., in) -> (..., out) through a 2-D (N, in) product: onnxruntime fuses a 2-D MatMul and
    its bias Add into one Gemm, and keeps them two passes over the output on more dimensions."""
    y = layer(x.reshape(-1, x.shape[-1]))
    return y.reshape(*x.shape[:-1], y.shape[-1])


class MLP(nn.Module):
    """One layer: Linear -> LayerNorm -> ReLU. (..., in) -> (..., out)."""

    def __init__(self, in_size: int, out_size: int) -> None:
        super().__init__()
        self.linear = nn.Linear(in_size, out_size)
        self.norm = nn.LayerNorm(out_size)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.relu(self.norm(linear_2d(self.linear, x)))


def masked_max_pool(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Max over dim -2 of the rows where ``mask`` is True; a row set with no True row pools to zeros.

    x: (..., N, H) float; mask: (..., N) bool. Returns (..., H). Padded rows never change the result, whatever
    they hold, because they are replaced by the dtype's minimum before the max.
    """
    low = torch.finfo(x.dtype).min
    pooled = x.masked_fill(~mask.unsqueeze(-1), low).amax(dim=-2)  # (..., H)
    return pooled * mask.any(dim=-1, keepdim=True).to(x.dtype)
