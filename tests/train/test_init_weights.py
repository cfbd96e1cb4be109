"""init_weights: a run starts from a checkpoint's or a bundle's weights.npz (fine-tuning)."""

from __future__ import annotations

import numpy as np
import torch

from densetnt.model import DenseTNT, ModelConfig
from densetnt.train.checkpoint import CHECKPOINT_FORMAT
from densetnt.train.trainer import initial_state


def test_initial_state_reads_a_weights_npz(tmp_path):
    model = DenseTNT(ModelConfig(hidden_size=16, subgraph_depth=1))
    np.savez(tmp_path / "weights.npz", **{k: v.detach().numpy() for k, v in model.state_dict().items()})
    other = DenseTNT(ModelConfig(hidden_size=16, subgraph_depth=1))
    assert not all(torch.equal(a, b) for a, b in zip(model.state_dict().values(), other.state_dict().values()))
    other.load_state_dict(initial_state(tmp_path / "weights.npz"))
    for k, v in model.state_dict().items():
        torch.testing.assert_close(other.state_dict()[k], v)


def test_initial_state_reads_a_checkpoint(tmp_path):
    model = DenseTNT(ModelConfig(hidden_size=16, subgraph_depth=1))
    torch.save({"format": CHECKPOINT_FORMAT, "model": model.state_dict()}, tmp_path / "best.pt")
    state = initial_state(tmp_path / "best.pt")
    assert set(state) == set(model.state_dict())


def test_a_target_frame_model_warm_starts_a_scene_model_and_a_different_model_is_refused(capsys):
    import pytest

    from densetnt.train.trainer import load_initial

    source = DenseTNT(ModelConfig(hidden_size=16, subgraph_depth=1))
    state = source.state_dict()
    scene = DenseTNT(ModelConfig(hidden_size=16, subgraph_depth=1, encoder="scene", global_radius_m=50.0))
    load_initial(scene, state, "source")
    torch.testing.assert_close(scene.state_dict()["subgraph.mlp0.linear.weight"], state["subgraph.mlp0.linear.weight"])
    assert "new: global_graph.rel_out.weight" in capsys.readouterr().out
    with pytest.raises(ValueError, match="a different model"):
        load_initial(DenseTNT(ModelConfig(hidden_size=32, subgraph_depth=1)), state, "source")


def _shared(bump: str) -> ModelConfig:
    kw = dict(hidden_size=16, subgraph_depth=1, encoder="scene", global_radius_m=50.0, goal_radius_m=12.0)
    return ModelConfig(**kw, goal_context="shared", goal_bump=bump)


def test_a_softplus_checkpoint_starts_a_log_bump_model_with_the_same_context_and_the_reverse_is_refused(tmp_path):
    import pytest

    from densetnt.model.goal_context import bump_state
    from densetnt.train.trainer import initial_weights
    from densetnt_rt.errors import ConfigError

    torch.manual_seed(0)
    soft = DenseTNT(_shared("softplus")).eval()
    with torch.no_grad():  # the squared-distance column spread around its bias, as trained weights have it
        soft.goal_context.key.weight[..., 3::4] *= 0.05
        soft.goal_context.key.bias[..., 3::4] = torch.tensor([[11.0], [12.0], [13.0]])
    config = {"model": soft.config.to_dict()}
    torch.save({"format": CHECKPOINT_FORMAT, "model": soft.state_dict(), "config": config}, tmp_path / "soft.pt")
    state, bump = initial_weights(tmp_path / "soft.pt")
    assert bump == "softplus"
    log = DenseTNT(_shared("log")).eval()
    log.load_state_dict(bump_state(state, bump, "log", "soft.pt"))
    gen = torch.Generator().manual_seed(1)
    elements = torch.cat([torch.randn(1, 9, 16, generator=gen), torch.randn(1, 9, 2, generator=gen) * 8.0,
                          torch.ones(1, 9, 1), torch.zeros(1, 9, 1)], -1)  # fmt: skip
    goals, mask = torch.randn(1, 20, 2, generator=gen) * 8.0, torch.ones(1, 9, dtype=torch.bool)
    for stage in range(3):
        st = torch.tensor([stage])
        with torch.no_grad():
            a = soft.goal_context.select(st, goals, elements, mask)
            b = log.goal_context.select(st, goals, elements, mask)
        torch.testing.assert_close(a, b, atol=2e-3, rtol=2e-3)
    np.savez(tmp_path / "weights.npz", **{k: v.detach().numpy() for k, v in log.state_dict().items()})
    (tmp_path / "model.json").write_text('{"model": {"goal_bump": "log"}}')
    state, bump = initial_weights(tmp_path / "weights.npz")
    assert bump == "log"
    with pytest.raises(ConfigError, match="weights.npz: its weights have goal_bump=log"):
        bump_state(state, bump, "softplus", str(tmp_path / "weights.npz"))
