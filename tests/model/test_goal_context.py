"""The shared goal context (model.goal_context = shared): the folded (G, 4) x (4, P) form equals the explicit
relative attention, it does not depend on the frame (so one pass in a scene frame serves every target), padded and
out-of-range elements never matter, a goal with nothing in range gets zeros, and the config guards it."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
import torch

from densetnt.model import DenseTNT, ModelConfig
from densetnt.model.attention import merge_heads
from densetnt.model.goal_context import log_bump_state
from densetnt.model.relative import D2_SCALE
from densetnt_rt.errors import ConfigError

H, RADIUS_M = 16, 25.0
CFG = ModelConfig(
    hidden_size=H,
    subgraph_depth=1,
    encoder="scene",
    global_radius_m=50.0,
    goal_radius_m=RADIUS_M,
    goal_context="shared",
    goal_heads=2,
)


def _inputs(seed: int = 0, b: int = 2, p: int = 9, g: int = 11):
    gen = torch.Generator().manual_seed(seed)
    e = torch.randn(b, p, H, generator=gen)
    xy = torch.randn(b, p, 2, generator=gen) * 15.0
    th = torch.rand(b, p, generator=gen) * 2 * math.pi
    poses = torch.cat([xy, th.cos()[..., None], th.sin()[..., None]], -1)
    mask = torch.ones(b, p, dtype=torch.bool)
    mask[1, -3:] = False
    goals = torch.randn(b, g, 2, generator=gen) * 20.0
    return e, poses, mask, goals


def _explicit(ctx, stage, goals, e, poses, mask):
    """The same attention written out per (goal, element) pair."""
    cs, nh = CFG.coord_scale, CFG.goal_heads
    b_, af, al, ad = ctx.key.select(e, stage).unflatten(-1, (nh, 4)).unbind(-1)  # (B, P, nh)
    ad = -(torch.exp(ad) if ctx.log_bump else torch.nn.functional.softplus(ad)) * D2_SCALE
    d = (goals[:, :, None] - poses[:, None, :, :2]) * cs  # (B, G, P, 2)
    c, s = poses[..., 2][:, None], poses[..., 3][:, None]
    fwd, left, d2 = c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1], (d * d).sum(-1)
    per_head = lambda t: t.permute(0, 2, 1)[:, :, None]  # noqa: E731  (B, P, nh) -> (B, nh, 1, P)
    logit = per_head(b_) + per_head(af) * fwd[:, None] + per_head(al) * left[:, None] + per_head(ad) * d2[:, None]
    near = ((goals[:, :, None] - poses[:, None, :, :2]) ** 2).sum(-1) <= RADIUS_M**2
    keep = (near & mask[:, None])[:, None]  # (B, 1, G, P)
    w = torch.softmax(logit.masked_fill(~keep, -1e30), -1) * keep.any(-1, keepdim=True)
    v = ctx.value.select(e, stage).unflatten(-1, (nh, H // nh)).transpose(1, 2)
    feats = torch.stack(
        [(w * fwd[:, None]).sum(-1), (w * left[:, None]).sum(-1), D2_SCALE * (w * d2[:, None]).sum(-1)], -1
    )
    return merge_heads(w @ v) + ctx.rel_out.select(merge_heads(feats), stage)


@pytest.mark.parametrize("bump", ["softplus", "log"])
@pytest.mark.parametrize("stage", [0, 2])
def test_folded_form_equals_the_explicit_attention(stage: int, bump: str) -> None:
    torch.manual_seed(0)
    ctx = DenseTNT(replace(CFG, goal_bump=bump)).goal_context
    e, poses, mask, goals = _inputs()
    st = torch.tensor([stage])
    with torch.no_grad():
        got = ctx.select(st, goals, torch.cat([e, poses], -1), mask)
        ref = _explicit(ctx, st, goals, e, poses, mask)
    torch.testing.assert_close(got, ref, atol=2e-5, rtol=1e-4)


def test_context_does_not_depend_on_the_frame() -> None:
    torch.manual_seed(1)
    ctx = DenseTNT(CFG).goal_context
    e, poses, mask, goals = _inputs(1)
    theta, shift = 2.1, torch.tensor([130.0, -75.0])
    rot = torch.tensor([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    moved = torch.cat([poses[..., :2] @ rot.T + shift, poses[..., 2:] @ rot.T], -1)
    st = torch.tensor([1])
    with torch.no_grad():
        a = ctx.select(st, goals, torch.cat([e, poses], -1), mask)
        b = ctx.select(st, goals @ rot.T + shift, torch.cat([e, moved], -1), mask)
    torch.testing.assert_close(a, b, atol=1e-4, rtol=1e-4)


def test_padded_and_far_elements_never_matter_and_an_empty_goal_gets_zeros() -> None:
    torch.manual_seed(2)
    ctx = DenseTNT(CFG).goal_context
    e, poses, mask, goals = _inputs(2)
    st = torch.tensor([0])
    far = poses.clone()
    far[:, :, :2] += 1000.0  # every element out of range of every goal
    e2, p2 = e.clone(), poses.clone()
    e2[1, -3:] = 99.0  # padded elements, changed
    p2[1, -3:, :2] = goals[1, :3]
    with torch.no_grad():
        base = ctx.select(st, goals, torch.cat([e, poses], -1), mask)
        changed = ctx.select(st, goals, torch.cat([e2, p2], -1), mask)
        empty = ctx.select(st, goals, torch.cat([e, far], -1), mask)
    torch.testing.assert_close(base[1], changed[1])
    assert empty.abs().max() < 1e-12  # zeros, up to the e^-60 weights of floored keys


def test_the_scorer_reads_the_shared_context() -> None:
    torch.manual_seed(3)
    model = DenseTNT(CFG).eval()
    e, poses, mask, goals = _inputs(3)
    elements = torch.cat([e, poses], -1)
    gm = torch.ones(goals.shape[:2], dtype=torch.bool)
    ctx, pre, pm = torch.randn(2, H), torch.zeros(2, 1, 2, 2), torch.zeros(2, 1, 2, dtype=torch.bool)
    st = torch.tensor([0])
    with torch.no_grad():
        lp = model.score_goals(st, goals, gm, elements, mask, ctx, pre, pm)
        model.goal_context.value.weight.mul_(2.0)
        lp2 = model.score_goals(st, goals, gm, elements, mask, ctx, pre, pm)
    assert torch.allclose(lp.exp().sum(-1), torch.ones(2, 1)) and not torch.allclose(lp, lp2)


def test_a_log_bump_starts_at_the_same_width_and_a_converted_state_keeps_the_context() -> None:
    torch.manual_seed(4)
    soft = DenseTNT(CFG).eval()
    log = DenseTNT(replace(CFG, goal_bump="log")).eval()
    raw = torch.linspace(-3.0, 3.0, 7)
    torch.testing.assert_close(log.goal_context.bump_weight(raw + math.log(10.0)), -10.0 * raw.exp() * D2_SCALE)
    start = [m.goal_context.bump_weight(m.goal_context.key.bias[:, 3::4]) for m in (soft, log)]
    torch.testing.assert_close(start[1], start[0], rtol=1e-4, atol=0.0)  # both start at a 10 m bump
    with torch.no_grad():  # the squared-distance column near 12, as trained weights have it
        soft.goal_context.key.weight[..., 3::4] *= 0.05
        soft.goal_context.key.bias[..., 3::4] = 12.0
    log.load_state_dict(log_bump_state(soft.state_dict(), 12.0))
    e, poses, mask, goals = _inputs(4)
    st = torch.tensor([2])
    with torch.no_grad():
        a = soft.goal_context.select(st, goals, torch.cat([e, poses], -1), mask)
        b = log.goal_context.select(st, goals, torch.cat([e, poses], -1), mask)
        log.load_state_dict(soft.state_dict())  # unconverted: exp(12) is no width at all
        c = log.goal_context.select(st, goals, torch.cat([e, poses], -1), mask)
    torch.testing.assert_close(a, b, atol=2e-3, rtol=2e-3)
    assert (a - c).abs().max() > 1e-2


def test_config_guards() -> None:
    with pytest.raises(ConfigError, match="needs encoder=scene"):
        ModelConfig(goal_context="shared")
    with pytest.raises(ConfigError, match="goal_radius_m > 0"):
        ModelConfig(encoder="scene", goal_context="shared")
    with pytest.raises(ConfigError, match="goal_context must be"):
        ModelConfig(encoder="scene", goal_context="both")
    with pytest.raises(ConfigError, match="goal_bump must be"):
        replace(CFG, goal_bump="square")
    with pytest.raises(ConfigError, match="goal_bump belongs to goal_context=shared"):
        ModelConfig(goal_bump="log")
