"""Relative-pose attention for the scene-shared encoder: attention between polylines (and from goals to
polylines) that sees only where one is relative to the other, so the features do not depend on any frame.

Poses are (x, y, cos, sin) per polyline (:mod:`densetnt_rt.vectorise.poses`). Each query weights a few relative
features of each key with learnt per-head weights u, added to its logits, and gets the attention-weighted mean
of those features as a second output:

- polyline i -> polyline j (:func:`pair_attention`): j's forward and left offset in i's frame, their squared
  distance, and the cos and sin of the heading difference;
- goal g -> element p (:func:`goal_attention`): p's offset from g (x, y in the target frame) and their squared
  distance.

Every feature is an inner product of a query-side and a key-side vector, up to a term that is the same for every
key (which the softmax ignores): the squared distance |p_j|^2 - 2 p_i . p_j + |p_i|^2 too. So they all fold into
q k^T as a few more columns (and into the values for the outputs): no pass over the (query, key) scores beyond
the softmax. Lengths are times ``coord_scale``, squared distances times ``D2_SCALE`` more (O(1) at 30 m). The
padding mask folds into the product too; keys farther than a radius (0: none) get a steep float bias (one more
product and a clamp, no boolean tensors: onnxruntime is slow on those), and a zero-valued sentinel key catches
a query with no key in range, so it gets zeros. tests/model/test_relative.py checks the folded form against the
explicit one.
"""

from __future__ import annotations

import math

import torch

from densetnt.model.attention import MASKED_LOGIT, floor_logits

NUM_PAIR_FEATURES = 5  # forward, left, squared distance, cos and sin of the heading difference
NUM_GOAL_FEATURES = 3  # x and y offset of the element from the goal, squared distance
D2_SCALE = 0.1  # (coord_scale * d)^2 * D2_SCALE: 0.9 at 30 m, 10 at 100 m


SENTINEL_LOGIT = -1.0e3  # an extra key of value zero: a query with no real key in range attends to it alone
RADIUS_SHARPNESS = 1.0e4  # logit per m^2 beyond the radius: exp() underflows 1 mm out
RADIUS_FLOOR = 3.0 * SENTINEL_LOGIT  # far below the sentinel; bounded, as softmax is slow on huge negatives


def radius_bias(a: torch.Tensor, b: torch.Tensor, radius_m: float) -> torch.Tensor | None:
    """(N, Nq, Nk + 1) logit bias: 0 within ``radius_m`` of the query, -RADIUS_SHARPNESS (d^2 - r^2) beyond, 0
    for the sentinel key (last); float ops only (one product and a clamp). None for radius 0 (every key)."""
    if radius_m <= 0:
        return None
    k = RADIUS_SHARPNESS
    big = torch.full_like(b[:, :1, 0], 1.0e30)  # the sentinel: never penalised
    key_term = torch.cat([k * (radius_m * radius_m - (b * b).sum(-1)), big], 1).unsqueeze(1)  # (N, 1, Nk + 1)
    b1 = torch.cat([b, torch.zeros_like(b[:, :1])], 1)  # (N, Nk + 1, 2)
    bias = torch.baddbmm(key_term, a, b1.transpose(1, 2), alpha=2.0 * k) - k * (a * a).sum(-1, keepdim=True)
    return bias.clamp(min=RADIUS_FLOOR, max=0.0)


def _attend(q, k, v, q_extra, k_extra, key_valid, bias):
    """softmax(q k^T / sqrt(d) + q_extra k_extra^T + bias) over the real keys and a sentinel key of value zero.

    q (N, h, Nq, D), k, v (N, h, Nk, D), q_extra (N, h, Nq, R), k_extra (N, Nk, R) (shared by the heads),
    key_valid (N, Nk) bool, bias (N, Nq, Nk + 1) from :func:`radius_bias` or None. The padding mask folds into
    the product as one more column; a query with no real key (in range) attends to the sentinel alone. Returns
    (att v (N, h, Nq, D), att k_extra (N, h, Nq, R), the attention on real keys (N, h, Nq, 1): 1, or 0 for a query
    with none).
    """
    n, h = q.shape[:2]
    dt = q.dtype
    ke = k_extra.unsqueeze(1).expand(n, h, *k_extra.shape[1:])  # (N, h, Nk, R)
    pad = torch.zeros(key_valid.shape, dtype=dt, device=q.device).masked_fill(~key_valid, 2 * MASKED_LOGIT)
    keys = torch.cat([k, ke, pad[:, None, :, None].expand(n, h, -1, 1)], -1)  # (N, h, Nk, D + R + 1)
    sentinel = torch.zeros_like(keys[:, :, :1])
    sentinel[..., -1] = SENTINEL_LOGIT
    keys = torch.cat([keys, sentinel], 2)  # (N, h, Nk + 1, D + R + 1)
    query = torch.cat([q * (1.0 / math.sqrt(q.shape[-1])), q_extra, torch.ones_like(q[..., :1])], -1)
    scores = torch.matmul(query, keys.transpose(-1, -2))  # (N, h, Nq, Nk + 1)
    if bias is not None:
        scores = scores + bias.unsqueeze(1)
    scores = floor_logits(scores)  # masked, far and sentinel keys: off onnxruntime's slow softmax path
    real = key_valid.to(dt)[:, None, :, None].expand(n, h, -1, 1)
    vals = torch.cat([v, ke, real], -1)  # (N, h, Nk, D + R + 1)
    vals = torch.cat([vals, torch.zeros_like(vals[:, :, :1])], 2)  # the sentinel's value: zero
    out = torch.matmul(torch.softmax(scores, dim=-1), vals)
    d, r = v.shape[-1], ke.shape[-1]
    return out[..., :d], out[..., d : d + r], out[..., d + r :]


def pair_attention(q, k, v, u, poses, key_valid, mask, coord_scale: float, query_poses=None):
    """Polyline self-attention with relative poses. q (N, h, Q, D), k, v (N, h, P, D); u (N, h, Q, 5) each
    query's weights of the NUM_PAIR_FEATURES features; poses (N, P, 4) the keys'; query_poses (N, Q, 4) the
    queries' (None: the keys', Q = P); key_valid (N, P); mask: :func:`radius_bias` or None.
    Returns att v (N, h, Q, D) and the attention-weighted features (N, h, Q, 5)."""
    qp = poses if query_poses is None else query_poses
    x, y, c, s = (qp[:, None, :, i] for i in range(4))  # (N, 1, Q): the query's pose
    uf, ul, ud, uc, us = u.unbind(-1)  # (N, h, P)
    w2 = ud * (D2_SCALE * coord_scale * coord_scale)  # weight of the squared distance in metres^2
    q_extra = torch.stack(
        [
            coord_scale * (uf * c - ul * s) - 2.0 * w2 * x,  # forward c dx + s dy, left c dy - s dx, dx = x_j - x_i
            coord_scale * (uf * s + ul * c) - 2.0 * w2 * y,
            uc * c - us * s,  # cos = c_i c_j + s_i s_j, sin = c_i s_j - s_i c_j
            uc * s + us * c,
            w2,  # |p_j|^2 (the |p_i|^2 term is the same for every key)
        ],
        -1,
    )
    k_extra = torch.cat([poses, (poses[..., :2] ** 2).sum(-1, keepdim=True)], -1)  # (N, P, 5)
    out, sums, has = _attend(q, k, v, q_extra, k_extra, key_valid, mask)
    sx, sy, sc, ss, sr = sums.unbind(
        -1
    )  # attention-weighted x_j, y_j, c_j, s_j, |p_j|^2  # attention-weighted x_j, y_j, c_j, s_j, |p_j|^2
    hq = has.squeeze(-1)
    dx, dy = sx - hq * x, sy - hq * y
    d2 = sr - 2.0 * (x * sx + y * sy) + hq * (x * x + y * y)
    feats = torch.stack(
        [
            coord_scale * (c * dx + s * dy),
            coord_scale * (c * dy - s * dx),
            (D2_SCALE * coord_scale * coord_scale) * d2,
            c * sc + s * ss,
            c * ss - s * sc,
        ],
        -1,
    )
    return out, feats


def goal_attention(q, k, v, u, goals, poses, key_valid, mask, coord_scale: float):
    """Goal-to-element attention with relative positions. q (N, h, G, D), k, v (N, h, P, D); u (N, h, G, 3)
    weights of NUM_GOAL_FEATURES; goals (N, G, 2); poses (N, P, 4); key_valid (N, P); mask: :func:`radius_bias`
    or None.
    Returns att v (N, h, G, D) and the attention-weighted features (N, h, G, 3)."""
    gx, gy = goals[:, None, :, 0], goals[:, None, :, 1]  # (N, 1, G)
    w2 = u[..., 2] * (D2_SCALE * coord_scale * coord_scale)
    q_extra = torch.stack([coord_scale * u[..., 0] - 2.0 * w2 * gx, coord_scale * u[..., 1] - 2.0 * w2 * gy, w2], -1)
    k_extra = torch.cat([poses[..., :2], (poses[..., :2] ** 2).sum(-1, keepdim=True)], -1)  # (N, P, 3)
    out, sums, has = _attend(q, k, v, q_extra, k_extra, key_valid, mask)
    sx, sy, sr = sums.unbind(-1)
    hq = has.squeeze(-1)
    d2 = sr - 2.0 * (gx * sx + gy * sy) + hq * (gx * gx + gy * gy)
    feats = torch.stack(
        [coord_scale * (sx - hq * gx), coord_scale * (sy - hq * gy), (D2_SCALE * coord_scale * coord_scale) * d2], -1
    )
    return out, feats
