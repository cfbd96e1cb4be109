"""The scene encoder's relative-pose attention: the folded products equal the explicit feature form, and the
encoder's features do not depend on the frame the poses are given in."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from densetnt.model import DenseTNT, ModelConfig
from densetnt.model.attention import MASKED_LOGIT
from densetnt.model.relative import D2_SCALE, goal_attention, pair_attention, radius_bias

CS = 0.1


def squared_distances(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """(N, Nq, 2) and (N, Nk, 2) points -> (N, Nq, Nk) squared distances (m^2), one product."""
    return torch.baddbmm((b * b).sum(-1).unsqueeze(1), a, b.transpose(1, 2), alpha=-2.0) + (a * a).sum(-1, keepdim=True)


def reference_attention(q, k, v, u, rel, mask):
    """pair_attention / goal_attention from explicit features rel (N, Nq, Nk, R) (already scaled):
    softmax(q k^T / sqrt(d) + u . rel) and (att v, att rel); it materialises (N, h, Nq, Nk, R)."""
    m = mask.unsqueeze(1)
    bias = (u.unsqueeze(-2) * rel.unsqueeze(1)).sum(-1)
    scores = (torch.matmul(q / math.sqrt(q.shape[-1]), k.transpose(-1, -2)) + bias).masked_fill(~m, MASKED_LOGIT)
    att = torch.softmax(scores, -1) * m.any(-1, keepdim=True).to(q.dtype)
    return torch.matmul(att, v), (att.unsqueeze(-1) * rel.unsqueeze(1)).sum(-2)


def pair_features(poses: torch.Tensor, coord_scale: float) -> torch.Tensor:
    """(N, P, 4) -> (N, P, P, 5): the pair features of j (axis 2) seen from i (axis 1), explicitly."""
    x, y, c, s = poses.unbind(-1)
    dx, dy = x[:, None, :] - x[:, :, None], y[:, None, :] - y[:, :, None]
    ci, si, cj, sj = c[:, :, None], s[:, :, None], c[:, None, :], s[:, None, :]
    return torch.stack(
        [
            coord_scale * (ci * dx + si * dy),
            coord_scale * (ci * dy - si * dx),
            D2_SCALE * coord_scale * coord_scale * (dx * dx + dy * dy),
            ci * cj + si * sj,
            ci * sj - si * cj,
        ],
        -1,
    )


def goal_features(goals: torch.Tensor, poses: torch.Tensor, coord_scale: float) -> torch.Tensor:
    """(N, G, 2), (N, P, 4) -> (N, G, P, 3): element minus goal and squared distance, scaled, explicitly."""
    d = poses[:, None, :, :2] - goals[:, :, None, :]
    d2 = (d * d).sum(-1, keepdim=True)
    return torch.cat([coord_scale * d, D2_SCALE * coord_scale * coord_scale * d2], -1)


def _mask(valid: torch.Tensor, d2: torch.Tensor, radius_m: float) -> torch.Tensor:
    """(N, Nq, Nk): real keys within the radius (every real key for 0)."""
    m = valid.unsqueeze(1).expand(d2.shape)
    return m & (d2 <= radius_m**2) if radius_m > 0 else m


def _poses(n: int, p: int, gen: torch.Generator) -> torch.Tensor:
    angle = torch.rand(n, p, generator=gen) * 2 * math.pi
    return torch.cat(
        [torch.randn(n, p, 2, generator=gen) * 30, torch.cos(angle)[..., None], torch.sin(angle)[..., None]], -1
    )


@pytest.mark.parametrize("radius_m", [0.0, 25.0])
def test_pair_attention_equals_the_explicit_features(radius_m):
    gen = torch.Generator().manual_seed(0)
    n, h, p, d = 2, 3, 9, 4
    q, k, v = (torch.randn(n, h, p, d, generator=gen) for _ in range(3))
    u = torch.randn(n, h, p, 5, generator=gen)
    poses = _poses(n, p, gen)
    valid = torch.rand(n, p, generator=gen) > 0.2
    xy = poses[..., :2]
    out, feats = pair_attention(q, k, v, u, poses, valid, radius_bias(xy, xy, radius_m), CS)
    full = _mask(valid, squared_distances(xy, xy), radius_m)
    ref_out, ref_feats = reference_attention(q, k, v, u, pair_features(poses, CS), full)
    torch.testing.assert_close(out, ref_out, atol=1e-4, rtol=1e-4)
    torch.testing.assert_close(feats, ref_feats, atol=1e-4, rtol=1e-4)


@pytest.mark.parametrize("radius_m", [0.0, 20.0])
def test_goal_attention_equals_the_explicit_features(radius_m):
    gen = torch.Generator().manual_seed(1)
    n, h, g, p, d = 2, 2, 11, 7, 4
    q = torch.randn(n, h, g, d, generator=gen)
    k, v = (torch.randn(n, h, p, d, generator=gen) for _ in range(2))
    u = torch.randn(n, h, g, 3, generator=gen)
    goals, poses = torch.randn(n, g, 2, generator=gen) * 30, _poses(n, p, gen)
    valid = torch.rand(n, p, generator=gen) > 0.2
    out, feats = goal_attention(q, k, v, u, goals, poses, valid, radius_bias(goals, poses[..., :2], radius_m), CS)
    full = _mask(valid, squared_distances(goals, poses[..., :2]), radius_m)
    ref_out, ref_feats = reference_attention(q, k, v, u, goal_features(goals, poses, CS), full)
    torch.testing.assert_close(out, ref_out, atol=1e-4, rtol=1e-4)
    torch.testing.assert_close(feats, ref_feats, atol=1e-4, rtol=1e-4)
    assert radius_m == 0 or (~full.any(-1)).any()  # some goal with no key in range: it gets zeros, not NaN
    assert torch.isfinite(out).all()


def test_scene_features_do_not_depend_on_the_frame_of_the_poses():
    torch.manual_seed(0)
    cfg = ModelConfig(hidden_size=32, subgraph_depth=1, encoder="scene", global_radius_m=40.0, goal_radius_m=30.0)
    model = DenseTNT(cfg).eval()
    gen = torch.Generator().manual_seed(2)
    b, p, v = 2, 8, 5
    vectors = torch.randn(b, p, v, cfg.num_features, generator=gen)
    vmask = torch.rand(b, p, v, generator=gen) > 0.2
    pmask = vmask.any(-1)
    poses = _poses(b, p, gen)
    theta = 0.9
    rot = torch.tensor([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]], dtype=torch.float32)
    moved = torch.cat([poses[..., :2] @ rot.T + torch.tensor([7.0, -40.0]), poses[..., 2:] @ rot.T], -1)
    with torch.no_grad():
        a, ctx_a = model.encode(vectors, vmask, pmask, poses)
        c, ctx_c = model.encode(vectors, vmask, pmask, moved)
    real = pmask[:, None, :, None].expand(-1, 3, -1, cfg.hidden_size)
    h = cfg.hidden_size
    assert (a[..., :h] - c[..., :h]).abs()[real].max() < 1e-4
    torch.testing.assert_close(ctx_a, ctx_c, atol=1e-4, rtol=1e-4)
    torch.testing.assert_close(a[..., h:], poses[:, None].expand(-1, 3, -1, -1))  # the poses as given, appended
