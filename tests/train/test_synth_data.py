"""On-the-fly synthetic samples: deterministic per seed, of the asked agent type, validation seeds disjoint."""

from __future__ import annotations

import numpy as np
import pytest

from densetnt.train.config import TrainConfig
from densetnt.train.data import SynthDataset
from densetnt.train.datasets import build_datasets
from densetnt.train.distributed import DistInfo
from densetnt_rt.scene.model import AGENT_TYPES
from densetnt_rt.vectorise import features as F


@pytest.mark.parametrize("agent", ["pedestrian", "cyclist"])
def test_synth_sample_is_deterministic_and_of_the_agent_type(agent):
    cfg = TrainConfig.from_dict({"data": {"source": "synth", "agent_type": agent}, "model": {"hidden_size": 16}})
    ds = SynthDataset(cfg.data, cfg.model, num_scenes=2, seed=5)
    a, b = ds[0], ds[0]
    np.testing.assert_array_equal(a.vectors, b.vectors)
    np.testing.assert_array_equal(a.goals, b.goals)
    assert a.vectors[0, 0, F.AGENT_TYPE + AGENT_TYPES.index(agent)] == 1.0  # polyline 0 is the target
    assert a.future_valid.any() and len(a.goals) > 0


def test_synth_train_and_validation_use_disjoint_seeds():
    import torch

    cfg = TrainConfig.from_dict(
        {"data": {"source": "synth", "synth_train_scenes": 10, "synth_val_scenes": 3, "synth_seed": 100}}
    )
    train, val = build_datasets(cfg, DistInfo(0, 1, 0, torch.device("cpu")))
    assert (len(train), len(val)) == (10, 3) and val.seed == 110
