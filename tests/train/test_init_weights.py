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
