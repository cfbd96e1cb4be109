"""``model.goal_route: element``: the target's distribution over its map elements, read at each candidate through
a Gaussian around it. It starts silent (a warm start from a model without it scores as before), reaches the
scores once trained, the kernel is the softmax it says, the training target peaks at the element nearest the true
goal, and the config guards it."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from densetnt.model.route import FLOOR, SIGMA_M, element_targets, kernel_log_weights, read_at
from densetnt.train.trainer import load_initial
from densetnt_rt.errors import ConfigError
from densetnt_rt.vectorise import features as F
from tests.model.inputs import goal_inputs, lane_routes, scene_inputs, scores_both_ways, tiny_model

SHARED = dict(
    subgraph_depth=1, encoder="scene", global_radius_m=50.0, goal_radius_m=12.0, goal_context="shared", goal_heads=2
)


def test_a_warm_start_without_the_route_scores_as_before():
    plain = tiny_model(**SHARED)
    route = tiny_model(seed=1, goal_route="element", **SHARED)
    load_initial(route, plain.state_dict(), "plain")
    assert route.route is not None and plain.route is None
    for a, b in zip(scores_both_ways(plain), scores_both_ways(route)):
        torch.testing.assert_close(a, b, atol=0, rtol=0)


def test_the_trained_route_changes_the_scores_in_every_scoring_path():
    plain = tiny_model(**SHARED)
    route = tiny_model(seed=1, goal_route="element", **SHARED)
    load_initial(route, plain.state_dict(), "plain")
    with torch.no_grad():
        route.scorer.route_in.weight.normal_(0.0, 0.5, generator=torch.Generator().manual_seed(9))
    whole, split = scores_both_ways(route)
    torch.testing.assert_close(whole, split, atol=1e-5, rtol=1e-5)
    before, _ = scores_both_ways(plain)
    real = torch.isfinite(before) & (before > -1e4)
    assert (whole[real] - before[real]).abs().max() > 1e-2


def test_a_route_model_needs_the_elements():
    route = tiny_model(goal_route="element", **SHARED)
    goals, goal_mask, prefixes, prefix_mask = goal_inputs(b=2, g_count=4, m=1)
    context = torch.zeros(2, 4, route.config.hidden_size)
    with pytest.raises(ValueError, match="elements"):
        route.score_context(torch.tensor([0]), goals, goal_mask, context, context[:, 0], prefixes, prefix_mask)


def test_the_kernel_is_a_softmax_of_the_squared_distance_over_real_elements():
    g = torch.Generator().manual_seed(0)
    points, centres = torch.randn(2, 7, 2, generator=g) * 10, torch.randn(2, 5, 2, generator=g) * 10
    mask = torch.tensor([[True, True, False, True, True], [True, False, False, False, True]])
    got = kernel_log_weights(points, centres, mask)
    d2 = ((points[:, :, None] - centres[:, None]) ** 2).sum(-1)
    want = torch.log_softmax((-d2 / (2 * SIGMA_M**2)).masked_fill(~mask[:, None], float("-inf")), -1)
    torch.testing.assert_close(got.exp(), want.exp(), atol=1e-6, rtol=0)
    assert got.exp()[~mask[:, None].expand_as(got)].max() == 0


def test_the_two_product_reading_is_the_log_sum_exp_of_kernel_and_probabilities():
    """read_at (the deployed form) against the direct log-sum-exp in float64, at submap distances: padded elements
    count for nothing, and a target with no real element reads the floor."""
    g = torch.Generator().manual_seed(4)
    points = torch.rand(3, 300, 2, generator=g, dtype=torch.float64) * 240 - 80
    centres = torch.rand(3, 60, 2, generator=g, dtype=torch.float64) * 240 - 80
    mask = torch.rand(3, 60, generator=g) > 0.3
    mask[2] = False
    lp = torch.log_softmax((torch.randn(3, 60, generator=g, dtype=torch.float64) * 8).masked_fill(~mask, -1e4), -1)
    got = read_at(points, centres, mask, lp).clamp(min=FLOOR)
    want = torch.logsumexp(kernel_log_weights(points, centres, mask) + lp.unsqueeze(1), -1).clamp(min=FLOOR)
    torch.testing.assert_close(got[:2], want[:2], atol=1e-9, rtol=0)
    assert (got[:2] > FLOOR).float().mean() > 0.5  # most points read real mass, not the floor
    assert (got[2] == FLOOR).all()
    moved = centres.clone()
    moved[~mask] += 1.0  # padded elements' centres are not read
    torch.testing.assert_close(read_at(points, moved, mask, lp)[:2], read_at(points, centres, mask, lp)[:2])


def test_the_training_target_peaks_at_the_element_nearest_the_true_goal():
    centres = torch.tensor([[[0.0, 0.0], [0.0, 10.0], [0.0, 20.0], [0.0, 30.0]]])
    mask = torch.tensor([[True, True, True, False]])
    true = torch.tensor([[[0.5, 9.0], [0.0, 31.0], [40.0, 0.0]]])  # near 1; near the padded 3 (real 2); far
    t = element_targets(true, centres, mask)  # (1, 3, 4)
    torch.testing.assert_close(t.sum(-1), torch.ones(1, 3))
    assert t[0, 0].argmax() == 1 and t[0, 1].argmax() == 2 and t[0, :, 3].max() == 0
    assert t[0, 0, 1] > 0.9


def test_the_route_loss_trains_the_route_head():
    model = tiny_model(goal_route="element", **SHARED)
    vectors, vmask, pmask = scene_inputs(b=2, p=6)
    vectors[..., F.KIND] = 0.0  # every polyline a map element
    poses = torch.randn(2, 6, 4, generator=torch.Generator().manual_seed(5)) * 5.0
    elements, context = model.encode(vectors, vmask, pmask, poses)
    emask = model.context_mask(vectors, vmask, pmask)
    true = torch.randn(2, 3, 2, generator=torch.Generator().manual_seed(3)) * 5.0
    nll = model.route_nll(elements, emask, context, true)  # (B, S)
    assert nll.shape == (2, 3) and torch.isfinite(nll).all()
    nll.sum().backward()
    assert model.route.out.weight.grad.abs().sum() > 0


def test_the_config_guards_goal_route():
    from densetnt.model import ModelConfig

    with pytest.raises(ConfigError, match="goal_route must be"):
        replace(ModelConfig(), goal_route="road")
    with pytest.raises(ConfigError, match="goal_route=element belongs to goal_context=shared"):
        replace(ModelConfig(), goal_route="element")
    with pytest.raises(ConfigError, match="goal_route=lane belongs to goal_context=shared"):
        replace(ModelConfig(), goal_route="lane")


def test_the_route_loss_leaves_the_encoder_alone():
    """The route head reads the encoder's features detached: its loss moves no weight the goal scores share."""
    model = tiny_model(goal_route="element", **SHARED)
    vectors, vmask, pmask = scene_inputs(b=2, p=6)
    vectors[..., F.KIND] = 0.0
    poses = torch.randn(2, 6, 4, generator=torch.Generator().manual_seed(5)) * 5.0
    elements, context = model.encode(vectors, vmask, pmask, poses)
    true = torch.randn(2, 3, 2, generator=torch.Generator().manual_seed(3)) * 5.0
    model.route_nll(elements, model.context_mask(vectors, vmask, pmask), context, true).sum().backward()
    moved = {n for n, p in model.named_parameters() if p.grad is not None and p.grad.abs().sum() > 0}
    assert moved and all(n.startswith("route.") for n in moved)


def test_the_route_weights_learn_at_their_own_rate():
    from densetnt.train.config import TrainConfig
    from densetnt.train.trainer import ROUTE_PARAMS, make_optimizer

    route = tiny_model(goal_route="element", **SHARED)
    cfg = TrainConfig()
    cfg = replace(cfg, optim=replace(cfg.optim, lr=1e-4, route_lr_factor=30.0))
    for name in ("adam", "sgd"):
        opt = make_optimizer(route, replace(cfg, optim=replace(cfg.optim, name=name)))
        rest, own = opt.param_groups
        names = {id(p): n for n, p in route.named_parameters()}
        assert {names[id(p)].startswith(ROUTE_PARAMS) for p in own["params"]} == {True}
        assert not any(names[id(p)].startswith(ROUTE_PARAMS) for p in rest["params"])
        assert len(own["params"]) + len(rest["params"]) == len(list(route.parameters()))
        assert rest["lr"] == 1e-4 and own["lr"] == pytest.approx(3e-3)
    (plain,) = make_optimizer(tiny_model(**SHARED), cfg).param_groups  # no route: one group at the rate
    assert plain["lr"] == 1e-4


def test_a_lane_head_started_from_an_element_model_scores_as_before():
    element = tiny_model(goal_route="element", **SHARED)
    lane = tiny_model(seed=1, goal_route="lane", **SHARED)
    load_initial(lane, element.state_dict(), "element")
    assert lane.route.lane is not None and element.route.lane is None
    for a, b in zip(scores_both_ways(element), scores_both_ways(lane)):
        torch.testing.assert_close(a, b, atol=0, rtol=0)


def test_the_lane_route_features_reach_the_element_distribution_and_the_scores():
    lane = tiny_model(goal_route="lane", **SHARED)
    with torch.no_grad():
        lane.scorer.route_in.weight.normal_(0.0, 0.5, generator=torch.Generator().manual_seed(9))
    before, _ = scores_both_ways(lane)
    with torch.no_grad():
        lane.route.lane.weight.normal_(0.0, 1.0, generator=torch.Generator().manual_seed(4))
    whole, split = scores_both_ways(lane)
    torch.testing.assert_close(whole, split, atol=1e-5, rtol=1e-5)
    real = torch.isfinite(before) & (before > -1e4)
    assert (whole[real] - before[real]).abs().max() > 1e-2
    vectors, vmask, pmask = scene_inputs(b=2, p=6)
    vectors[..., F.KIND] = 0.0
    poses = torch.randn(2, 6, 4, generator=torch.Generator().manual_seed(5)) * 5.0
    elements, context = lane.encode(vectors, vmask, pmask, poses)
    emask = lane.context_mask(vectors, vmask, pmask)
    true = torch.randn(2, 3, 2, generator=torch.Generator().manual_seed(3)) * 5.0
    lane.route_nll(elements, emask, context, true, lane_routes(2, 6)).sum().backward()
    assert lane.route.lane.weight.grad.abs().sum() > 0
    with pytest.raises(ValueError, match="lane route features"):
        lane.route_nll(elements, emask, context, true)


def test_a_lane_model_and_the_lane_route_vectoriser_go_together():
    from densetnt.model import ModelConfig
    from densetnt.train.config import TrainConfig

    cfg = TrainConfig()
    element = replace(ModelConfig(), encoder="scene", goal_radius_m=12.0, goal_context="shared", goal_route="element")
    polyline = replace(cfg.data.vectoriser, frame="polyline")
    cfg = replace(cfg, model=element, data=replace(cfg.data, vectoriser=polyline))
    lane_model = replace(element, goal_route="lane")
    lane_data = replace(cfg.data, vectoriser=replace(polyline, lane_route=True))
    for model, data in ((lane_model, cfg.data), (element, lane_data)):
        with pytest.raises(ConfigError, match="go together"):
            replace(cfg, model=model, data=data)
    assert replace(cfg, model=lane_model, data=lane_data).model.goal_route == "lane"
