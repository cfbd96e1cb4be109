"""``model.goal_target: mlp``: a hidden layer of the goal scorer over [goal feature, target context] that starts at
zero (a warm start from a model without it starts unchanged), is live once trained, reaches every scoring path,
and the config guards it."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from densetnt.train.trainer import load_initial
from densetnt_rt.errors import ConfigError
from tests.model.inputs import goal_inputs, scene_inputs, tiny_model

SHARED = dict(
    subgraph_depth=1, encoder="scene", global_radius_m=50.0, goal_radius_m=12.0, goal_context="shared", goal_heads=2
)


def _scores(model, stage: int = 1):
    vectors, vmask, pmask = scene_inputs(b=2, p=6)
    poses = torch.randn(2, 6, 4, generator=torch.Generator().manual_seed(5)) * 5.0
    elements, target_context = model.encode(vectors, vmask, pmask, poses)  # (B, S, P, E), (B, S, H)
    elements, target_context = elements[:, stage], target_context[:, stage]
    goals, goal_mask, prefixes, prefix_mask = goal_inputs(b=2, g_count=12, m=3)
    st = torch.tensor([stage])
    whole = model.score_goals(st, goals, goal_mask, elements, pmask, target_context, prefixes, prefix_mask)
    context = model.goal_context_of(st, goals, elements, pmask)
    split = model.score_context(st, goals, goal_mask, context, target_context, prefixes, prefix_mask)
    return whole, split


def test_a_warm_start_without_the_layer_scores_as_before():
    add = tiny_model(**SHARED)
    mlp = tiny_model(seed=1, goal_target="mlp", **SHARED)
    load_initial(mlp, add.state_dict(), "add")
    assert mlp.scorer.target_goal is not None and add.scorer.target_goal is None
    for a, b in zip(_scores(add), _scores(mlp)):
        torch.testing.assert_close(a, b, atol=0, rtol=0)


def test_the_trained_layer_changes_the_scores_in_every_scoring_path():
    add = tiny_model(**SHARED)
    mlp = tiny_model(seed=1, goal_target="mlp", **SHARED)
    load_initial(mlp, add.state_dict(), "add")
    with torch.no_grad():
        mlp.scorer.target_goal.out.weight.normal_(0.0, 0.5, generator=torch.Generator().manual_seed(9))
    whole, split = _scores(mlp)
    torch.testing.assert_close(whole, split, atol=1e-5, rtol=1e-5)  # the shared context's split equals the whole
    before, _ = _scores(add)
    real = torch.isfinite(before) & (before > -1e4)
    assert (whole[real] - before[real]).abs().max() > 1e-2


def test_the_config_guards_goal_target():
    from densetnt.model import ModelConfig

    with pytest.raises(ConfigError, match="goal_target must be"):
        replace(ModelConfig(), goal_target="concat")
