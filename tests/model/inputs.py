"""Random, correctly masked inputs for the three graph calls of a tiny model."""

from __future__ import annotations

import torch

from densetnt.model import DenseTNT, ModelConfig

V, F = 10, 30


def tiny_model(hidden: int = 16, seed: int = 0, **kw) -> DenseTNT:
    torch.manual_seed(seed)
    return DenseTNT(ModelConfig(hidden_size=hidden, **kw)).eval()


def scene_inputs(b: int = 2, p: int = 6, seed: int = 1):
    """vectors (B, P, V, F) with garbage in every padded slot, vector_mask, polyline_mask; row b has
    p - b real polylines, each with a random number of real vectors (at least one)."""
    g = torch.Generator().manual_seed(seed)
    vectors = torch.randn(b, p, V, F, generator=g) * 5
    counts = torch.randint(1, V + 1, (b, p), generator=g)
    vector_mask = torch.arange(V)[None, None, :] < counts[..., None]
    for i in range(b):
        vector_mask[i, p - i :] = False
    vectors[~vector_mask] = torch.randn(int((~vector_mask).sum()), F, generator=g) * 1e3
    return vectors, vector_mask, vector_mask.any(-1)


def goal_inputs(b: int = 2, g_count: int = 12, m: int = 3, seed: int = 2):
    """goals (B, G, 2) metres, goal_mask (B, G), prefixes (B, M, 2, 2), prefix_mask (B, M, 2)."""
    g = torch.Generator().manual_seed(seed)
    goals = torch.randn(b, g_count, 2, generator=g) * 20
    goal_mask = torch.ones(b, g_count, dtype=torch.bool)
    goal_mask[1, g_count - 3 :] = False
    prefixes = torch.randn(b, m, 2, 2, generator=g) * 15
    prefix_mask = torch.rand(b, m, 2, generator=g) > 0.3
    return goals, goal_mask, prefixes, prefix_mask


def scores_both_ways(model: DenseTNT, stage: int = 1):
    """A scene-encoder model's log-probs (B, M, G) of random goals scored whole (score_goals) and split (its shared
    goal context, then score_context; a goal_route model's with the target's elements)."""
    vectors, vmask, pmask = scene_inputs(b=2, p=6)
    poses = torch.randn(2, 6, 4, generator=torch.Generator().manual_seed(5)) * 5.0
    elements, target_context = model.encode(vectors, vmask, pmask, poses)  # (B, S, P, E), (B, S, H)
    elements, target_context = elements[:, stage], target_context[:, stage]
    goals, goal_mask, prefixes, prefix_mask = goal_inputs(b=2, g_count=12, m=3)
    st = torch.tensor([stage])
    context = model.goal_context_of(st, goals, elements, pmask)
    routes = lane_routes(2, 6) if model.route is not None and model.route.lane is not None else None
    route = (elements, pmask, routes) if model.route is not None else ()
    whole = model.score_goals(st, goals, goal_mask, elements, pmask, target_context, prefixes, prefix_mask, routes)
    split = model.score_context(st, goals, goal_mask, context, target_context, prefixes, prefix_mask, *route)
    return whole, split


def lane_routes(b: int, p: int, seed: int = 6) -> torch.Tensor:
    """(B, P, R) lane route features as the vectoriser writes them: about half the polylines reachable, with a
    route distance, hops and a lane-change flag; the rest zero; column 4 (links known) one."""
    from densetnt_rt.vectorise.lane_route import NUM_ROUTE_FEATURES

    g = torch.Generator().manual_seed(seed)
    r = torch.zeros(b, p, NUM_ROUTE_FEATURES)
    on = torch.rand(b, p, generator=g) > 0.5
    r[..., 0] = on.float()
    r[..., 1] = torch.rand(b, p, generator=g) * 3.0 * on
    r[..., 2] = torch.randint(0, 3, (b, p), generator=g) * 0.25 * on
    r[..., 3] = (torch.rand(b, p, generator=g) > 0.7) * on
    r[..., 4] = 1.0
    return r
