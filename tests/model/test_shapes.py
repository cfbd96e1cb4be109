"""The three graph calls have exactly the shapes of densetnt_rt.backend, and the stage picks a branch."""

from __future__ import annotations

import re

import numpy as np
import pytest
import torch

from densetnt.model import ModelConfig, TorchBackend
from densetnt.model.goal_scorer import PADDED_LOG_PROB
from densetnt_rt.errors import ConfigError
from tests.model.inputs import goal_inputs, scene_inputs, tiny_model


def test_encode_score_complete_shapes():
    model = tiny_model(hidden=24)
    vectors, vmask, pmask = scene_inputs(b=3, p=7)
    with torch.no_grad():
        elements, context = model.encode(vectors, vmask, pmask)
        assert elements.shape == (3, 3, 7, 24) and context.shape == (3, 3, 24)
        assert torch.equal(context, elements[:, :, 0])
        goals, gmask, prefixes, prefix_mask = goal_inputs(b=3, g_count=11, m=4)
        lp = model.score_goals(
            torch.tensor([2]), goals, gmask, elements[:, 2], pmask, context[:, 2], prefixes, prefix_mask
        )
        assert lp.shape == (3, 4, 11)
        probs = lp.exp() * gmask[:, None]
        assert torch.allclose(probs.sum(-1), torch.ones(3, 4), atol=1e-5)
        assert torch.all(lp[~gmask[:, None].expand_as(lp)] == PADDED_LOG_PROB)
        traj = model.complete(torch.randn(3, 5, 3, 2) * 10, elements, pmask, context)
        assert traj.shape == (3, 5, 80, 2)


def test_training_forward_shapes():
    model = tiny_model()
    vectors, vmask, pmask = scene_inputs()
    goals, gmask, _, _ = goal_inputs()
    lp, traj = model(vectors, vmask, pmask, goals, gmask, torch.randn(2, 3, 2), torch.ones(2, 3, dtype=torch.bool))
    assert lp.shape == (2, 3, 12) and traj.shape == (2, 80, 2)


def test_stage_selects_its_own_branch_parameters():
    model = tiny_model()
    vectors, vmask, pmask = scene_inputs()
    goals, gmask, prefixes, prefix_mask = goal_inputs()
    with torch.no_grad():
        elements, context = model.encode(vectors, vmask, pmask)
        e, c = elements[:, 1], context[:, 1]
        lp0 = model.score_goals(torch.tensor([0]), goals, gmask, e, pmask, c, prefixes, prefix_mask)
        lp1 = model.score_goals(torch.tensor([1]), goals, gmask, e, pmask, c, prefixes, prefix_mask)
        assert not torch.allclose(lp0, lp1)
        model.scorer.out.bias.data[0] += 5.0  # a constant shift of branch 0's logits: softmax-invariant
        model.scorer.out.weight.data[1] *= 2.0  # changes branch 1 only
        lp0b = model.score_goals(torch.tensor([0]), goals, gmask, e, pmask, c, prefixes, prefix_mask)
        lp1b = model.score_goals(torch.tensor([1]), goals, gmask, e, pmask, c, prefixes, prefix_mask)
    assert torch.allclose(lp0, lp0b, atol=1e-6)
    assert not torch.allclose(lp1, lp1b)


def test_torch_backend_speaks_numpy():
    model = tiny_model()
    backend = TorchBackend(model)
    vectors, vmask, pmask = (t.numpy() for t in scene_inputs())
    goals, gmask, prefixes, prefix_mask = (t.numpy() for t in goal_inputs())
    elements, context = backend.encode(vectors, vmask, pmask)
    assert elements.dtype == np.float32 and elements.shape == (2, 3, 6, 16)
    lp = backend.score_goals(
        np.array([1], dtype=np.int64),
        goals,
        gmask,
        elements[:, 1],
        pmask,
        context[:, 1],
        prefixes.astype(np.float32),
        prefix_mask,
    )
    traj = backend.complete(np.zeros((2, 4, 3, 2), np.float32), elements, pmask, context)
    assert lp.dtype == np.float32 and lp.shape == (2, 3, 12) and traj.shape == (2, 4, 80, 2)
    with torch.no_grad():
        ref = model.encode(*(torch.from_numpy(a) for a in (vectors, vmask, pmask)))[0].numpy()
    np.testing.assert_array_equal(elements, ref)


@pytest.mark.parametrize(
    "bad, message",
    [
        ({"horizons_s": (3.0, 5.0)}, "horizons_s needs 3 values, got 2"),
        ({"horizons_s": (3.0, 9.0, 8.0)}, "horizons_s must increase"),
        ({"future_steps": 60}, "horizon 8.0 s is past future_steps"),
        ({"hidden_size": 30, "subgraph_heads": 4}, "subgraph_heads=4 must divide hidden_size=30"),
    ],
)
def test_model_config_rejects_inconsistent_sizes(bad, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        ModelConfig(**bad)


def test_model_config_round_trip_and_horizon_steps():
    cfg = ModelConfig(hidden_size=64, horizons_s=(2.0, 4.0, 6.0), future_steps=60)
    assert cfg.horizon_steps == (19, 39, 59)
    assert ModelConfig.from_dict(cfg.to_dict()) == cfg
