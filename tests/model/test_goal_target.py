"""``model.goal_target: mlp``: a hidden layer of the goal scorer over [goal feature, target context] that starts at
zero (a warm start from a model without it starts unchanged), is live once trained, reaches every scoring path,
and the config guards it."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from densetnt.train.trainer import load_initial
from densetnt_rt.errors import ConfigError
from tests.model.inputs import scores_both_ways, tiny_model

SHARED = dict(
    subgraph_depth=1, encoder="scene", global_radius_m=50.0, goal_radius_m=12.0, goal_context="shared", goal_heads=2
)


def test_a_warm_start_without_the_layer_scores_as_before():
    add = tiny_model(**SHARED)
    mlp = tiny_model(seed=1, goal_target="mlp", **SHARED)
    load_initial(mlp, add.state_dict(), "add")
    assert mlp.scorer.target_goal is not None and add.scorer.target_goal is None
    for a, b in zip(scores_both_ways(add), scores_both_ways(mlp)):
        torch.testing.assert_close(a, b, atol=0, rtol=0)


def test_the_trained_layer_changes_the_scores_in_every_scoring_path():
    add = tiny_model(**SHARED)
    mlp = tiny_model(seed=1, goal_target="mlp", **SHARED)
    load_initial(mlp, add.state_dict(), "add")
    with torch.no_grad():
        mlp.scorer.target_goal.out.weight.normal_(0.0, 0.5, generator=torch.Generator().manual_seed(9))
    whole, split = scores_both_ways(mlp)
    torch.testing.assert_close(whole, split, atol=1e-5, rtol=1e-5)  # the shared context's split equals the whole
    before, _ = scores_both_ways(add)
    real = torch.isfinite(before) & (before > -1e4)
    assert (whole[real] - before[real]).abs().max() > 1e-2


def test_the_config_guards_goal_target():
    from densetnt.model import ModelConfig

    with pytest.raises(ConfigError, match="goal_target must be"):
        replace(ModelConfig(), goal_target="concat")
