"""The map context of a goal cell that no target enters (``model.goal_context: shared``), so one pass serves every
target of a scene whose candidates share the cell (the scene lattice, ``goals.lattice: scene``).

The paper's goal-to-map attention asks from the goal's feature, an MLP of its position in the target frame, so
every target pays for its own. Here each element p says, from its own feature, how much a goal at g should
listen to it: a content logit b_p plus weights of g's forward and left offset in p's own frame and of their
squared distance (the last kept negative, so each element is a bump around itself, tilted along its heading).
Those features are bilinear in g, so the logits are one (G, 4) x (4, P) product per head with no query
projection: [g_x, g_y, 1, |g|^2] against four element-side numbers. The values are the elements' projected
features plus the attention-weighted offsets and distance (folded the same way), as in
:func:`~densetnt.model.relative.goal_attention`. Only relative geometry enters, so the result is the same in the
target frame (training) as in any scene frame (deployment). Keys beyond ``radius_m`` and padded elements are
masked; a zero-valued sentinel key catches a goal with no element in range.
"""

from __future__ import annotations

import torch
from torch import nn

from densetnt.model.attention import MASKED_LOGIT, floor_logits, merge_heads
from densetnt.model.branch import BranchLinear
from densetnt.model.relative import D2_SCALE, SENTINEL_LOGIT, radius_bias

BUMP_INIT = 10.0  # initial squared-distance weight: logit -1 at 10 m, -4 at 20 m (coord_scale 0.1)


class SharedGoalContext(nn.Module):
    """Per-branch goal context: goals (B, G, 2), elements (B, P, H + 4) of branch ``stage`` (poses in the goals'
    frame), polyline_mask (B, P) -> (B, G, H)."""

    def __init__(self, branches: int, hidden_size: int, heads: int, coord_scale: float, radius_m: float) -> None:
        super().__init__()
        self.heads, self.hidden_size, self.coord_scale, self.radius_m = heads, hidden_size, coord_scale, radius_m
        self.key = BranchLinear(branches, hidden_size, heads * 4)  # b, forward, left, squared distance per head
        self.value = BranchLinear(branches, hidden_size, hidden_size)
        self.rel_out = BranchLinear(branches, heads * 3, hidden_size, bias=False)
        with torch.no_grad():
            assert self.key.bias is not None
            self.key.bias[:, 3::4] = BUMP_INIT

    def select(
        self, stage: torch.Tensor, goals: torch.Tensor, elements: torch.Tensor, polyline_mask: torch.Tensor
    ) -> torch.Tensor:
        b_, p_ = elements.shape[:2]
        nh, cs, d2 = self.heads, self.coord_scale, D2_SCALE
        e, pose = elements[..., : self.hidden_size], elements[..., self.hidden_size :]
        px, py = pose[..., 0:1] * cs, pose[..., 1:2] * cs  # (B, P, 1): broadcast over the heads
        c, s = pose[..., 2:3], pose[..., 3:4]
        bias, af, al, ad = self.key.select(e, stage).unflatten(-1, (nh, 4)).unbind(-1)  # (B, P, nh)
        ad = -torch.nn.functional.softplus(ad) * d2
        pad = torch.zeros_like(polyline_mask, dtype=e.dtype).masked_fill(~polyline_mask, 2 * MASKED_LOGIT)
        u, w = c * px + s * py, c * py - s * px  # p's own forward and left coordinates of the origin, negated
        keys = torch.stack(
            [
                af * c - al * s - 2.0 * ad * px,
                af * s + al * c - 2.0 * ad * py,
                bias - af * u - al * w + ad * (px * px + py * py) + pad.unsqueeze(-1),
                ad,
            ],
            -1,
        ).permute(0, 2, 3, 1)  # (B, nh, 4, P)
        sentinel = torch.zeros_like(keys[..., :1])
        sentinel[:, :, 2] = SENTINEL_LOGIT
        keys = torch.cat([keys, sentinel], -1)  # (B, nh, 4, P + 1)
        gs = goals * cs
        gx, gy = gs[..., 0:1], gs[..., 1:2]  # (B, G, 1)
        query = torch.cat([gx, gy, torch.ones_like(gx), gx * gx + gy * gy], -1).unsqueeze(1)  # (B, 1, G, 4)
        scores = torch.matmul(query, keys)  # (B, nh, G, P + 1)
        radius = radius_bias(goals, pose[..., :2], self.radius_m)
        if radius is not None:
            scores = scores + radius.unsqueeze(1)
        scores = floor_logits(scores)  # masked, far and sentinel keys: off onnxruntime's slow softmax path
        real = polyline_mask.to(e.dtype).unsqueeze(-1)
        hs = self.hidden_size // nh
        v = self.value.select(e, stage).unflatten(-1, (nh, hs)).transpose(1, 2)  # (B, nh, P, hs)
        extra = torch.cat([c, s, u, w, px, py, px * px + py * py, real], -1)  # (B, P, 8)
        vals = torch.cat([v, extra.unsqueeze(1).expand(b_, nh, p_, 8)], -1)
        vals = torch.cat([vals, torch.zeros_like(vals[:, :, :1])], 2)  # the sentinel's value: zero
        out = torch.matmul(torch.softmax(scores, -1), vals)  # (B, nh, G, hs + 8)
        sc, ss, su, sw, sx, sy, sr, has = out[..., hs:].unbind(-1)
        gx, gy = gx.squeeze(-1).unsqueeze(1), gy.squeeze(-1).unsqueeze(1)  # (B, 1, G)
        feats = torch.stack(
            [
                gx * sc + gy * ss - su,  # weighted forward offset of g
                gy * sc - gx * ss - sw,  # weighted left offset of g
                d2 * ((gx * gx + gy * gy) * has - 2.0 * (gx * sx + gy * sy) + sr),
            ],
            -1,
        )  # (B, nh, G, 3)
        context = merge_heads(out[..., :hs]) + self.rel_out.select(merge_heads(feats), stage)
        return context  # (B, G, H)
