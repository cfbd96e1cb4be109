"""Checkpoints: weights-only round trip, the model rebuilt from the checkpoint alone, and exact resume
(2 epochs in one go == 1 epoch, then --resume for the 2nd: identical weights and optimizer state)."""

from __future__ import annotations

import json

import pytest
import torch

from densetnt.train.checkpoint import LAST, load_checkpoint, model_from_checkpoint
from densetnt.train.config import TrainConfig
from densetnt.train.distributed import DistInfo
from densetnt.train.trainer import Trainer
from densetnt_rt.errors import ModelError
from tests.model.inputs import goal_inputs, scene_inputs
from tests.train.scenes import write_scenes

SINGLE = DistInfo(0, 1, 0, torch.device("cpu"))


def _cfg(tmp_path, out: str, epochs: int) -> TrainConfig:
    return TrainConfig.from_dict(
        {
            "model": {"hidden_size": 16},
            "epochs": epochs,
            "batch_size": 4,
            "micro_batch_size": 2,
            "optim": {"lr_step_epochs": 1},
            "out_dir": str(tmp_path / out),
            "max_val_scenes": 0,
            "log_every_steps": 1,
            "data": {
                "train_dir": str(tmp_path / "train"),
                "val_dir": str(tmp_path / "val"),
                "cache_dir": str(tmp_path / "cache"),
            },
        }
    )


@pytest.fixture()
def scenes(tmp_path):
    write_scenes(tmp_path / "train", range(6))
    write_scenes(tmp_path / "val", [10, 11])
    return tmp_path


def test_exact_resume(scenes):
    straight = Trainer(_cfg(scenes, "a", 2), SINGLE).fit()
    Trainer(_cfg(scenes, "b", 1), SINGLE).fit()
    resumed = Trainer(_cfg(scenes, "b", 2), SINGLE, resume=True)
    assert resumed.epoch == 1 and resumed.step == 2
    again = resumed.fit()
    a, b = load_checkpoint(scenes / "a" / LAST), load_checkpoint(scenes / "b" / LAST)
    assert a["epoch"] == b["epoch"] == 2 and a["step"] == b["step"] == 4
    for k in a["model"]:
        assert torch.equal(a["model"][k], b["model"][k]), k
    for (ka, va), (kb, vb) in zip(a["optimizer"]["state"].items(), b["optimizer"]["state"].items()):
        assert ka == kb and all(torch.equal(va[n], vb[n]) for n in va)
    assert a["scheduler"] == b["scheduler"] and a["scheduler"]["last_epoch"] == 2
    assert straight["val_loss"] == again["val_loss"] and straight["lr"] == pytest.approx(0.3e-3)
    log = [json.loads(line) for line in (scenes / "b" / "log.jsonl").read_text().splitlines()]
    assert [r["epoch"] for r in log if r["event"] == "epoch"] == [1, 2]
    assert (scenes / "b" / "loss.png").stat().st_size > 1000


def test_checkpoint_rebuilds_the_model_alone(scenes):
    Trainer(_cfg(scenes, "c", 1), SINGLE).fit()
    model, cfg = model_from_checkpoint(scenes / "c" / LAST)
    assert cfg.model.hidden_size == 16 and not model.training
    trained = Trainer(_cfg(scenes, "c", 1), SINGLE, resume=True).model.eval()
    vectors, vmask, pmask = scene_inputs()
    goals, gmask, _, _ = goal_inputs()
    args = (vectors, vmask, pmask, goals, gmask, torch.randn(2, 3, 2), torch.ones(2, 3, dtype=torch.bool))
    with torch.no_grad():
        for x, y in zip(model(*args), trained(*args)):
            assert torch.equal(x, y)


def test_a_file_that_is_not_a_checkpoint_is_a_clear_error(tmp_path):
    bad = tmp_path / "x.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(ModelError, match="x.pt"):
        load_checkpoint(bad)
    torch.save({"format": "other"}, bad)
    with pytest.raises(ModelError, match="not a densetnt.checkpoint/1"):
        load_checkpoint(bad)
    with pytest.raises(ModelError, match="no such checkpoint"):
        load_checkpoint(tmp_path / "missing.pt")
