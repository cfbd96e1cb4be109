"""Blocks against reference computations: masked attention, masked max-pool, branch layers, the path prior."""

from __future__ import annotations

import math

import pytest
import torch

from densetnt.model.attention import SelfAttention, masked_attention, merge_heads, split_heads
from densetnt.model.branch import BranchLinear, BranchMLP
from densetnt.model.completer import interpolation_weights
from densetnt.model.layers import linear_2d, masked_max_pool


@pytest.mark.parametrize("fold_mask", [False, True])
def test_masked_attention_equals_softmax_over_the_real_keys_only(fold_mask):
    g = torch.Generator().manual_seed(0)
    q, k, v = (torch.randn(2, 5, 8, generator=g) for _ in range(3))
    mask = torch.tensor([[True, False, True, True, False], [False, False, False, False, False]])
    out = masked_attention(q, k, v, mask, fold_mask=fold_mask)
    real = mask[0]
    w = torch.softmax(q[0] @ k[0, real].T / math.sqrt(8), dim=-1)
    torch.testing.assert_close(out[0], w @ v[0, real], atol=1e-6, rtol=0)
    assert torch.all(out[1] == 0)  # no real key: exactly zero, not NaN


@pytest.mark.parametrize("fold_mask", [False, True])
def test_masked_attention_broadcasts_mask_over_heads(fold_mask):
    q, k, v = torch.randn(2, 3, 4, 6), torch.randn(2, 3, 5, 6), torch.randn(2, 3, 5, 6)
    mask = torch.rand(2, 5) > 0.4
    mask[:, 0] = True
    out = masked_attention(q, k, v, mask[:, None, :], fold_mask=fold_mask)
    for h in range(3):
        torch.testing.assert_close(out[:, h], masked_attention(q[:, h], k[:, h], v[:, h], mask), atol=1e-6, rtol=0)


def test_folding_the_mask_into_the_keys_changes_no_result():
    g = torch.Generator().manual_seed(1)
    q, k, v = (
        torch.randn(3, 2, 40, 16, generator=g),
        torch.randn(3, 2, 300, 16, generator=g),
        torch.randn(3, 2, 300, 16, generator=g),
    )
    mask = torch.rand(3, 300, generator=g) > 0.3
    mask[2] = False  # a row of queries with no real key
    a = masked_attention(q, k, v, mask[:, None, :])
    b = masked_attention(q, k, v, mask[:, None, :], fold_mask=True)
    torch.testing.assert_close(a, b, atol=1e-6, rtol=1e-5)
    assert torch.all(b[2] == 0)


def test_without_the_empty_row_guard_a_row_with_no_real_key_is_a_finite_mean_of_the_values():
    q, k, v = torch.randn(2, 4, 8), torch.randn(2, 5, 8), torch.randn(2, 5, 8)
    mask = torch.tensor([[True, False, True, True, False], [False] * 5])
    out = masked_attention(q, k, v, mask, floor=True, zero_empty=False)
    torch.testing.assert_close(out[0], masked_attention(q, k, v, mask)[0], atol=1e-6, rtol=0)
    torch.testing.assert_close(out[1], v[1].mean(0).expand(4, 8), atol=1e-5, rtol=0)


def test_self_attention_reads_its_heads_as_column_slices_of_the_split_head_layout():
    """Same result as split_heads -> attention over the head axis -> merge_heads, on every polyline with a real
    vector (an all-padding polyline's rows are left to the max-pool, which drops them)."""
    torch.manual_seed(0)
    sa = SelfAttention(64, 2)
    x, mask = torch.randn(2, 30, 10, 64), torch.rand(2, 30, 10) < 0.8
    mask[0, 3] = False
    q, k, v = (split_heads(t, 2) for t in linear_2d(sa.qkv, x).chunk(3, dim=-1))  # (B, P, nh, V, hs)
    want = merge_heads(masked_attention(q, k, v, mask.unsqueeze(-2), floor=True))
    got = sa(x, mask)
    real = mask.any(-1)
    torch.testing.assert_close(got[real], want[real], atol=1e-6, rtol=0)
    assert torch.isfinite(got).all()


def test_masked_max_pool():
    x = torch.tensor([[[1.0, -5.0], [3.0, 9.0], [100.0, 100.0]], [[7.0, 7.0], [0.0, 0.0], [0.0, 0.0]]])
    mask = torch.tensor([[True, True, False], [False, False, False]])
    out = masked_max_pool(x, mask)
    assert out.tolist() == [[3.0, 9.0], [0.0, 0.0]]


def test_branch_linear_modes_agree():
    torch.manual_seed(0)
    lin = BranchLinear(3, 4, 5)
    x = torch.randn(2, 3, 7, 4)
    every = lin.every(x)
    for s in range(3):
        ref = x[:, s] @ lin.weight[s] + lin.bias[s]
        torch.testing.assert_close(lin.select(x[:, s], torch.tensor([s])), ref)
        torch.testing.assert_close(every[:, s], ref)
        torch.testing.assert_close(lin.every_shared(x[:, 0])[:, s], x[:, 0] @ lin.weight[s] + lin.bias[s])
    mlp = BranchMLP(3, 4, 5)
    torch.testing.assert_close(mlp.every(x)[:, 2], mlp.select(x[:, 2], torch.tensor([2])))


def test_interpolation_weights_pass_through_the_goals():
    w = interpolation_weights((29, 49, 79), 80)  # (T, S)
    goals = torch.tensor([[3.0, 30.0], [5.0, 40.0], [-5.0, 80.0]])
    path = w @ goals  # (T, 2)
    torch.testing.assert_close(path[29], goals[0])
    torch.testing.assert_close(path[49], goals[1])
    torch.testing.assert_close(path[79], goals[2])
    torch.testing.assert_close(path[14], goals[0] * 15 / 30)  # step 14 is 1.5 s: half way from the origin
    torch.testing.assert_close(path[39], (goals[0] + goals[1]) / 2)
    w2 = interpolation_weights((9, 19, 29), 40)  # steps past the last goal continue the last segment
    torch.testing.assert_close(w2[39], torch.tensor([0.0, -1.0, 2.0]))
