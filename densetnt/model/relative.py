"""Relative-pose attention for the scene-shared encoder: attention between polylines (and from goals to
polylines) that sees only where one is relative to the other, so the features do not depend on any frame.

Poses are (x, y, cos, sin) per polyline (:mod:`densetnt_rt.vectorise.poses`). Each query weights a few relative
features of each key with learnt per-head weights u, added to its logits, and gets the attention-weighted mean
of those features as a second output:

- polyline i -> polyline j (:func:`pair_attention`): j's forward and left offset in i's frame, their distance,
  and the cos and sin of the heading difference;
- goal g -> element p (:func:`goal_attention`): p's offset from g (x, y in the target frame) and the distance.

Every feature but the distance is an inner product of a query-side and a key-side vector, up to a term constant
over the keys, which the softmax ignores: those fold into q k^T as a few more columns (and into the values), so
only the distance costs an elementwise pass over the (query, key) scores (and is left out of the second output).
Keys farther than a radius are masked (0: none; the padding mask then folds into the product too). :func:`reference_attention` computes the same from explicit (query, key, feature) tensors (tests).
"""

from __future__ import annotations

import math

import torch

from densetnt.model.attention import MASKED_LOGIT

NUM_PAIR_FEATURES = 5  # forward, left, distance, cos and sin of the heading difference
NUM_GOAL_FEATURES = 3  # x and y offset of the element from the goal, distance


def distances(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """(N, Nq, 2) and (N, Nk, 2) points -> (N, Nq, Nk) distances, from |a|^2 + |b|^2 - 2 a.b (one product; a few
    centimetres of float32 rounding at 200 m)."""
    sq = torch.baddbmm((b * b).sum(-1).unsqueeze(1), a, b.transpose(1, 2), alpha=-2.0) + (a * a).sum(-1, keepdim=True)
    return torch.sqrt(sq.clamp_min(1e-6))


def key_mask(key_valid: torch.Tensor, dist_m: torch.Tensor, radius_m: float) -> torch.Tensor:
    """(N, Nk) real keys and (N, Nq, Nk) distances -> (N, Nq, Nk) bool: real and within ``radius_m`` (0: any)."""
    mask = key_valid.unsqueeze(-2).expand(dist_m.shape)
    return mask & (dist_m <= radius_m) if radius_m > 0 else mask


def _attend(q, k, v, q_extra, k_extra, dist_weight, dist, key_valid, mask):
    """softmax(q k^T / sqrt(d) + q_extra k_extra^T + dist_weight * dist) over the real keys.

    q (N, h, Nq, D), k, v (N, h, Nk, D), q_extra (N, h, Nq, R), k_extra (N, Nk, R) (shared by the heads),
    dist_weight (N, h, Nq), dist (N, Nq, Nk), key_valid (N, Nk) bool and, for a radius, mask (N, Nq, Nk) bool
    (None: every real key; its mask then folds into the product as one more column). Returns (att v
    (N, h, Nq, D), att k_extra (N, h, Nq, R), has_key (N, 1, Nq, 1) float); a query with no key gets zeros.
    """
    n, h = q.shape[:2]
    ke = k_extra.unsqueeze(1).expand(n, h, *k_extra.shape[1:])
    qq = [q * (1.0 / math.sqrt(q.shape[-1])), q_extra]
    kk = [k, ke]
    if mask is None:  # the padding bias as a key column matched by a column of ones (no pass over the scores)
        bias = torch.zeros(key_valid.shape, dtype=q.dtype).masked_fill(~key_valid, MASKED_LOGIT)
        qq.append(torch.ones_like(q[..., :1]))
        kk.append(bias[:, None, :, None].expand(n, h, -1, 1))
    scores = torch.matmul(torch.cat(qq, -1), torch.cat(kk, -1).transpose(-1, -2))  # (N, h, Nq, Nk)
    scores = torch.addcmul(scores, dist_weight.unsqueeze(-1), dist.unsqueeze(1))
    if mask is not None:
        scores = scores.masked_fill(~mask.unsqueeze(1), MASKED_LOGIT)
        has_key = mask.any(-1)[:, None, :, None]
    else:
        has_key = key_valid.any(-1)[:, None, None, None]
    has = has_key.to(q.dtype).expand(-1, 1, q.shape[2], 1)
    out = torch.matmul(torch.softmax(scores, dim=-1), torch.cat([v, ke], -1)) * has
    d = v.shape[-1]
    return out[..., :d], out[..., d:], has


def pair_attention(q, k, v, u, poses, dist, key_valid, mask, coord_scale: float):
    """Polyline self-attention with relative poses. q, k, v (N, h, P, D); u (N, h, P, 5) each query's weights
    of the NUM_PAIR_FEATURES logit features; poses (N, P, 4); dist (N, P, P) metres; key_valid (N, P); mask
    (N, P, P) or None. Returns att v (N, h, P, D) and the attention-weighted features but the distance
    (N, h, P, 4): forward, left, cos, sin."""
    c, s = poses[:, None, :, 2], poses[:, None, :, 3]  # (N, 1, P): the query's heading
    x, y = poses[:, None, :, 0], poses[:, None, :, 1]
    uf, ul, ud, uc, us = u.unbind(-1)  # (N, h, P)
    q_extra = torch.stack(
        [
            coord_scale * (uf * c - ul * s),  # forward = c_i dx + s_i dy, left = c_i dy - s_i dx (dx = x_j - x_i)
            coord_scale * (uf * s + ul * c),
            uc * c - us * s,  # cos = c_i c_j + s_i s_j, sin = c_i s_j - s_i c_j
            uc * s + us * c,
        ],
        -1,
    )
    out, sums, has = _attend(q, k, v, q_extra, poses, ud * coord_scale, dist, key_valid, mask)
    sx, sy, sc, ss = sums.unbind(-1)  # attention-weighted x_j, y_j, c_j, s_j (zero for a query with no key)
    has = has.squeeze(-1)
    dx, dy = sx - has * x, sy - has * y
    feats = torch.stack(
        [coord_scale * (c * dx + s * dy), coord_scale * (c * dy - s * dx), c * sc + s * ss, c * ss - s * sc], -1
    )
    return out, feats


def goal_attention(q, k, v, u, goals, poses, dist, key_valid, mask, coord_scale: float):
    """Goal-to-element attention with relative positions. q (N, h, G, D), k, v (N, h, P, D); u (N, h, G, 3)
    weights of NUM_GOAL_FEATURES; goals (N, G, 2); poses (N, P, 4); dist (N, G, P); key_valid (N, P); mask
    (N, G, P) or None. Returns att v (N, h, G, D) and the attention-weighted offset from the goal (N, h, G, 2)."""
    q_extra = coord_scale * u[..., :2]  # u . (p - g) = u . p - u . g; the second term is the same for every key
    out, sums, has = _attend(q, k, v, q_extra, poses[..., :2], u[..., 2] * coord_scale, dist, key_valid, mask)
    return out, coord_scale * (sums - has * goals[:, None])


def reference_attention(q, k, v, u, rel, mask):
    """The same as the two above from explicit features rel (N, Nq, Nk, R) (already scaled): softmax(q k^T /
    sqrt(d) + u . rel) and (att v, att rel) (their second outputs leave out the distance). For tests; it
    materialises (N, h, Nq, Nk, R)."""
    m = mask.unsqueeze(1)
    bias = (u.unsqueeze(-2) * rel.unsqueeze(1)).sum(-1)
    scores = (torch.matmul(q / math.sqrt(q.shape[-1]), k.transpose(-1, -2)) + bias).masked_fill(~m, MASKED_LOGIT)
    att = torch.softmax(scores, -1) * m.any(-1, keepdim=True).to(q.dtype)
    return torch.matmul(att, v), (att.unsqueeze(-1) * rel.unsqueeze(1)).sum(-2)


def pair_features(poses: torch.Tensor, coord_scale: float) -> torch.Tensor:
    """(N, P, 4) -> (N, P, P, 5): the pair features of j (axis 2) seen from i (axis 1), explicitly (tests)."""
    x, y, c, s = poses.unbind(-1)
    dx, dy = x[:, None, :] - x[:, :, None], y[:, None, :] - y[:, :, None]
    ci, si, cj, sj = c[:, :, None], s[:, :, None], c[:, None, :], s[:, None, :]
    dist = torch.sqrt(dx * dx + dy * dy + 1e-6)
    return torch.stack(
        [
            coord_scale * (ci * dx + si * dy),
            coord_scale * (ci * dy - si * dx),
            coord_scale * dist,
            ci * cj + si * sj,
            ci * sj - si * cj,
        ],
        -1,
    )


def goal_features(goals: torch.Tensor, poses: torch.Tensor, coord_scale: float) -> torch.Tensor:
    """(N, G, 2), (N, P, 4) -> (N, G, P, 3): element minus goal and distance, scaled, explicitly (tests)."""
    d = poses[:, None, :, :2] - goals[:, :, None, :]
    dist = torch.sqrt((d * d).sum(-1) + 1e-6)
    return coord_scale * torch.cat([d, dist.unsqueeze(-1)], -1)
