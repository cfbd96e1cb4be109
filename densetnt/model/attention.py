"""Masked multi-head attention that export and padding both survive.

Padded keys get a large negative logit (never -inf) and a query whose keys are all padding is multiplied by
zero, so it gets exactly zero instead of NaN, in eager torch and after ONNX export (no reliance on SDPA).
"""

from __future__ import annotations

import math

import torch
from torch import nn

from densetnt.model.layers import linear_2d

MASKED_LOGIT = -1.0e9  # added to the logit of a padded key: exp() of it underflows to exactly 0
SOFTMAX_RANGE = 60.0  # logits more than this below their row's maximum are raised to it (weight e^-60 = 9e-27)


def floor_logits(scores: torch.Tensor) -> torch.Tensor:
    """``scores`` with every logit at least its row's maximum - SOFTMAX_RANGE (last axis): masked keys, keys
    beyond a radius and any other logit that far below the maximum are raised to it.

    onnxruntime's Softmax takes a slow path on inputs far below the row maximum (exp of < -87 relative: 12-25x
    slower on rows where most keys are masked, measured on 939 x 470 scores), which masked and out-of-range keys
    always are. Raised to e^-60 of the largest weight they stay negligible (below float32 resolution once summed
    with it), and the row stays on the fast path: two passes over the scores instead of a 12x slower softmax."""
    return torch.maximum(scores, scores.amax(dim=-1, keepdim=True) - SOFTMAX_RANGE)


def masked_attention(
    q: torch.Tensor,
    k: torch.Tensor,
    v: torch.Tensor,
    key_mask: torch.Tensor,
    fold_mask: bool = False,
    floor: bool = False,
    zero_empty: bool = True,
) -> torch.Tensor:
    """softmax(q k^T / sqrt(d)) v over the keys where ``key_mask`` is True.

    q: (..., Nq, D); k, v: (..., Nk, D) with the same leading dims; key_mask: (..., Nk) bool, broadcast over the
    query rows and over leading dims of size 1. Returns (..., Nq, D); a row with no real key is zero.

    The mask is an additive bias on the logits, MASKED_LOGIT for a padded key, so the softmax weights of padded
    keys are exactly zero; the guard zeroes the rows with no real key. By default the bias is added to the
    (Nq, Nk) scores in the q k^T product; ``fold_mask`` instead appends it to every key as one more feature,
    matched by a 1 appended to every query, so q' k'^T is the biased scores with no separate pass over them.
    That costs a copy of q and k and pays where the scores are much larger than q and k (many keys: attention
    over the polylines of a submap), not over a few keys (the vectors of one polyline); without it the scale
    1/sqrt(d) multiplies the scores in the product (onnxruntime folds it into the MatMul) instead of q.
    ``floor`` applies :func:`floor_logits` (where padding is common: the vectors of a polyline). ``zero_empty``
    False skips the guard where the caller drops the rows with no real key anyway (the padded vectors of an
    all-padding polyline, which the max-pool ignores): they are then a finite mean of the values, not zero.
    """
    lead, nq, nk, d = q.shape[:-2], q.shape[-2], k.shape[-2], q.shape[-1]
    bias = torch.zeros(key_mask.shape, dtype=q.dtype, device=q.device).masked_fill(~key_mask, MASKED_LOGIT)
    bias = bias.unsqueeze(-2).expand(*lead, 1, nk).reshape(-1, 1, nk)  # (N, 1, Nk)
    k3 = k.reshape(-1, nk, d)
    if fold_mask:
        q3 = (q * (1.0 / math.sqrt(d))).reshape(-1, nq, d)
        q3 = torch.cat([q3, torch.ones_like(q3[..., :1])], dim=-1)  # (N, Nq, D + 1)
        k3 = torch.cat([k3, bias.transpose(1, 2)], dim=-1)  # (N, Nk, D + 1)
        scores = torch.bmm(q3, k3.transpose(1, 2))  # (N, Nq, Nk)
    else:
        scores = torch.baddbmm(bias, q.reshape(-1, nq, d), k3.transpose(1, 2), alpha=1.0 / math.sqrt(d))
    if floor:
        scores = floor_logits(scores)
    out = torch.bmm(torch.softmax(scores, dim=-1), v.reshape(-1, nk, v.shape[-1]))  # (N, Nq, Dv)
    if not zero_empty:
        return out.reshape(*lead, nq, v.shape[-1])
    has_key = key_mask.any(dim=-1, keepdim=True).unsqueeze(-1).expand(*lead, 1, 1).reshape(-1, 1, 1)
    return (out * has_key.to(out.dtype)).reshape(*lead, nq, v.shape[-1])


def split_heads(x: torch.Tensor, heads: int) -> torch.Tensor:
    """(..., N, H) -> (..., heads, N, H / heads)."""
    *lead, n, h = x.shape
    return x.reshape(*lead, n, heads, h // heads).transpose(-2, -3)


def merge_heads(x: torch.Tensor) -> torch.Tensor:
    """(..., heads, N, D) -> (..., N, heads * D)."""
    x = x.transpose(-2, -3)
    return x.reshape(*x.shape[:-2], x.shape[-2] * x.shape[-1])


class SelfAttention(nn.Module):
    """Multi-head self-attention with padding: (..., N, H), mask (..., N) -> (..., N, H); rows whose keys are
    all padding are a finite mean of the values (the sub-graph's max-pool drops them).

    Head h reads columns [h hs, (h + 1) hs) of each of q, k and v, as :func:`split_heads` lays them out, but as
    column slices of the one qkv product: no head axis is transposed in and out (the graph's largest tensors,
    (B, P, V, H), would be copied four times per block)."""

    def __init__(self, hidden_size: int, heads: int) -> None:
        super().__init__()
        self.heads = heads
        self.qkv = nn.Linear(hidden_size, 3 * hidden_size)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        parts = linear_2d(self.qkv, x).chunk(3 * self.heads, dim=-1)  # q heads, k heads, v heads: (..., N, hs)
        nh = self.heads
        heads = [
            masked_attention(parts[h], parts[nh + h], parts[2 * nh + h], mask, floor=True, zero_empty=False)
            for h in range(nh)
        ]  # (..., N, hs) each: padding is common
        return torch.cat(heads, dim=-1)
