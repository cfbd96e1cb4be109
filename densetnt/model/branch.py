"""Per-branch layers: one weight set per stage (3 s, 5 s, 8 s), stacked on a leading S axis.

Each layer runs in two modes: ``select(x, stage)`` applies the branch picked by an int64 ``stage`` tensor of
shape (1,) (an index into the stacked parameters, so one exported graph serves every stage), ``every(x)``
applies branch s to slice s of x, all branches in one batched op.
"""

from __future__ import annotations

import math

import torch
from torch import nn


class BranchLinear(nn.Module):
    """S independent Linear(in, out) layers, initialised like nn.Linear."""

    def __init__(self, branches: int, in_size: int, out_size: int, bias: bool = True) -> None:
        super().__init__()
        bound = 1.0 / math.sqrt(in_size)
        self.weight = nn.Parameter(torch.empty(branches, in_size, out_size).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.empty(branches, out_size).uniform_(-bound, bound)) if bias else None

    def select(self, x: torch.Tensor, stage: torch.Tensor) -> torch.Tensor:
        """x: (..., in), stage: (1,) int64 -> (..., out) with branch ``stage``. A 2-D (N, in) product, which
        onnxruntime fuses with the bias into one Gemm."""
        x2 = x.reshape(-1, x.shape[-1])
        y = torch.matmul(x2, self.weight.index_select(0, stage).squeeze(0))
        y = y if self.bias is None else y + self.bias.index_select(0, stage).squeeze(0)
        return y.reshape(*x.shape[:-1], y.shape[-1])

    def every(self, x: torch.Tensor) -> torch.Tensor:
        """x: (B, S, N, in) -> (B, S, N, out), branch s on slice s."""
        y = torch.einsum("bsni,sio->bsno", x, self.weight)
        return y if self.bias is None else y + self.bias[None, :, None, :]

    def every_shared(self, x: torch.Tensor) -> torch.Tensor:
        """x: (B, N, in), the same input for every branch -> (B, S, N, out)."""
        y = torch.einsum("bni,sio->bsno", x, self.weight)
        return y if self.bias is None else y + self.bias[None, :, None, :]


class BranchLayerNorm(nn.Module):
    """S LayerNorms over the last axis with their own gain and shift."""

    def __init__(self, branches: int, size: int, eps: float = 1e-5) -> None:
        super().__init__()
        self.eps = eps
        self.size = size
        self.weight = nn.Parameter(torch.ones(branches, size))
        self.bias = nn.Parameter(torch.zeros(branches, size))

    def _norm(self, x: torch.Tensor) -> torch.Tensor:
        return nn.functional.layer_norm(x, (self.size,), eps=self.eps)  # a constant shape: TorchScript-exportable

    def select(self, x: torch.Tensor, stage: torch.Tensor) -> torch.Tensor:
        """x: (..., H), stage: (1,) int64 -> (..., H)."""
        gain = self.weight.index_select(0, stage).squeeze(0)
        return self._norm(x) * gain + self.bias.index_select(0, stage).squeeze(0)

    def every(self, x: torch.Tensor) -> torch.Tensor:
        """x: (B, S, N, H) -> (B, S, N, H)."""
        return self._norm(x) * self.weight[None, :, None, :] + self.bias[None, :, None, :]


class BranchMLP(nn.Module):
    """S MLP layers (Linear -> LayerNorm -> ReLU). ``norm=False`` drops the LayerNorm: for a layer fed with a
    few raw coordinates, where LayerNorm(W x + b) would forget |x| (it is nearly scale-invariant in x)."""

    def __init__(self, branches: int, in_size: int, out_size: int, norm: bool = True) -> None:
        super().__init__()
        self.linear = BranchLinear(branches, in_size, out_size)
        self.norm = BranchLayerNorm(branches, out_size) if norm else None

    def select(self, x: torch.Tensor, stage: torch.Tensor) -> torch.Tensor:
        y = self.linear.select(x, stage)
        return torch.relu(y if self.norm is None else self.norm.select(y, stage))

    def every(self, x: torch.Tensor) -> torch.Tensor:
        y = self.linear.every(x)
        return torch.relu(y if self.norm is None else self.norm.every(y))
