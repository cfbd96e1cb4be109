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

import math

import torch
from torch import nn

from densetnt.model.attention import MASKED_LOGIT, floor_logits, merge_heads
from densetnt.model.branch import BranchLinear
from densetnt.model.config import CONTEXT_POSE_TERMS as POSE_TERMS
from densetnt.model.relative import D2_SCALE, SENTINEL_LOGIT, radius_bias
from densetnt_rt.errors import ConfigError

BUMP_INIT = 10.0  # initial squared-distance weight: logit -1 at 10 m, -4 at 20 m (coord_scale 0.1)


class SharedGoalContext(nn.Module):
    """Per-branch goal context: goals (B, G, 2), elements (B, P, H + 4) of branch ``stage`` (poses in the goals'
    frame), polyline_mask (B, P) -> (B, G, H)."""

    def __init__(
        self, branches: int, hidden_size: int, heads: int, coord_scale: float, radius_m: float, bump: str = "softplus"
    ) -> None:
        super().__init__()
        self.heads, self.hidden_size, self.coord_scale, self.radius_m = heads, hidden_size, coord_scale, radius_m
        self.log_bump = bump == "log"
        self.key = BranchLinear(branches, hidden_size, heads * 4)  # b, forward, left, squared distance per head
        self.value = BranchLinear(branches, hidden_size, hidden_size)
        self.rel_out = BranchLinear(branches, heads * 3, hidden_size, bias=False)
        with torch.no_grad():
            assert self.key.bias is not None
            self.key.bias[:, 3::4] = math.log(BUMP_INIT) if self.log_bump else BUMP_INIT

    def bump_weight(self, raw: torch.Tensor) -> torch.Tensor:
        """The (negative) weight of the squared distance from its key projection ``raw``: -softplus(raw) or
        -exp(raw), times D2_SCALE."""
        return -(torch.exp(raw) if self.log_bump else torch.nn.functional.softplus(raw)) * D2_SCALE

    def select(
        self, stage: torch.Tensor, goals: torch.Tensor, elements: torch.Tensor, polyline_mask: torch.Tensor
    ) -> torch.Tensor:
        """The context in one pass: :meth:`attend` on :meth:`keys`."""
        return self.attend(stage, goals, self.keys(stage, elements), polyline_mask)

    def keys(self, stage: torch.Tensor, elements: torch.Tensor) -> torch.Tensor:
        """Everything an element contributes, from its own feature and pose alone: elements (B, P, H + 4) ->
        (B, P, K) = [key numbers (nh x 4) | value features (H) | POSE_TERMS]. Computed once per scene and stage,
        then gathered per tile of goals (the runtime's cache), so no element is projected twice."""
        nh, cs = self.heads, self.coord_scale
        e, pose = elements[..., : self.hidden_size], elements[..., self.hidden_size :]
        x, y = pose[..., 0:1], pose[..., 1:2]
        px, py = x * cs, y * cs  # (B, P, 1): broadcast over the heads
        c, s = pose[..., 2:3], pose[..., 3:4]
        bias, af, al, ad = self.key.select(e, stage).unflatten(-1, (nh, 4)).unbind(-1)  # (B, P, nh)
        ad = self.bump_weight(ad)
        u, w = c * px + s * py, c * py - s * px  # p's own forward and left coordinates of the origin, negated
        r2 = px * px + py * py
        k4 = torch.stack(
            [af * c - al * s - 2.0 * ad * px, af * s + al * c - 2.0 * ad * py, bias - af * u - al * w + ad * r2, ad],
            -1,
        )  # (B, P, nh, 4)
        value = self.value.select(e, stage)  # (B, P, H)
        return torch.cat([k4.flatten(-2), value, c, s, u, w, px, py, r2, x, y], -1)

    def attend(
        self, stage: torch.Tensor, goals: torch.Tensor, keys: torch.Tensor, polyline_mask: torch.Tensor
    ) -> torch.Tensor:
        """goals (B, G, 2) and the elements' :meth:`keys` (B, P, K), both in one frame, polyline_mask (B, P) ->
        context (B, G, H)."""
        b_, p_ = keys.shape[:2]
        nh, cs, d2, hs = self.heads, self.coord_scale, D2_SCALE, self.hidden_size // self.heads
        k4, v, terms = keys.split([nh * 4, self.hidden_size, len(POSE_TERMS)], -1)
        n_extra = POSE_TERMS.index("x_m")  # cos ... r2: attended like the values; x_m, y_m: for the radius
        real = polyline_mask.to(keys.dtype).unsqueeze(-1)  # (B, P, 1)
        pad = (1.0 - real) * (2 * MASKED_LOGIT)
        k4 = k4.unflatten(-1, (nh, 4))
        k4 = torch.cat([k4[..., :2], k4[..., 2:3] + pad.unsqueeze(-1), k4[..., 3:]], -1)
        sentinel = torch.zeros_like(k4[:, :1])
        sentinel[..., 2] = SENTINEL_LOGIT
        k4 = torch.cat([k4, sentinel], 1).permute(0, 2, 3, 1)  # (B, nh, 4, P + 1)
        gs = goals * cs
        gx, gy = gs[..., 0:1], gs[..., 1:2]  # (B, G, 1)
        query = torch.cat([gx, gy, torch.ones_like(gx), gx * gx + gy * gy], -1).unsqueeze(1)  # (B, 1, G, 4)
        scores = torch.matmul(query, k4)  # (B, nh, G, P + 1)
        radius = radius_bias(goals, terms[..., n_extra : n_extra + 2], self.radius_m)
        if radius is not None:
            scores = scores + radius.unsqueeze(1)
        scores = floor_logits(scores)  # masked, far and sentinel keys: off onnxruntime's slow softmax path
        v = v.unflatten(-1, (nh, hs)).transpose(1, 2)  # (B, nh, P, hs)
        extra = torch.cat([terms[..., :n_extra], real], -1)  # c, s, u, w, px, py, r2, real: (B, P, 8)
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


def log_bump_state(state: dict[str, torch.Tensor], at: float | None = None) -> dict[str, torch.Tensor]:
    """A "softplus" model's ``state`` for a "log" model: each squared-distance column x of the shared context's
    key layer (its weight and bias) replaced by the tangent of log(softplus(x)) at ``at`` (default: each column's
    own bias), so exp of it matches softplus(x) to first order there. A state without a shared context is
    returned as it is."""
    names = ("goal_context.key.weight", "goal_context.key.bias")
    if not all(n in state for n in names):
        return state
    bias = state[names[1]][..., 3::4]  # (S, nh)
    x0 = bias.clone() if at is None else torch.full_like(bias, at)
    slope = torch.sigmoid(x0) / torch.nn.functional.softplus(x0)  # (S, nh)
    offset = torch.log(torch.nn.functional.softplus(x0)) - slope * x0
    out = dict(state)
    weight = state[names[0]].clone()  # (S, H, nh x 4)
    weight[..., 3::4] *= slope.unsqueeze(-2)
    out[names[0]] = weight
    out[names[1]] = state[names[1]].clone()
    out[names[1]][..., 3::4] = bias * slope + offset
    return out


def bump_state(state: dict[str, torch.Tensor], source: str, target: str, where: str) -> dict[str, torch.Tensor]:
    """``state`` of a model with ``goal_bump`` ``source`` made to start a ``target`` one (``where``: its file,
    for the error): as it is, or converted softplus -> log (:func:`log_bump_state`)."""
    if source == target:
        return state
    if (source, target) == ("softplus", "log"):
        return log_bump_state(state)
    raise ConfigError(f"{where}: its weights have goal_bump={source}; they cannot start a goal_bump={target} model")
