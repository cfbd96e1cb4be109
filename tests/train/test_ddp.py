"""Two gloo processes under torchrun train a few steps through the CLI, and their averaged gradients give the
same weights as one process seeing the same global batches."""

from __future__ import annotations

import os
import subprocess
import sys

import torch

from densetnt.model import DenseTNT, ModelConfig
from densetnt.train.checkpoint import LAST, load_checkpoint
from tests.conftest import timeout_s
from tests.train.scenes import write_scenes

TIMEOUT_S = timeout_s(600)  # a hang guard (the run takes ~10 s here)


def _train_args(tmp_path, out: str) -> list[str]:
    return [
        "train",
        "--train-dir",
        str(tmp_path / "scenes"),
        "-o",
        str(tmp_path / out),
        "--epochs",
        "1",
        "--batch-size",
        "4",
        "--cache-dir",
        str(tmp_path / "cache"),
        "--set",
        "model.hidden_size=16",
        "--set",
        "max_val_scenes=0",
        "--set",
        "log_every_steps=1",
        "--set",
        "optim.name=sgd",
        "--lr",
        "0.05",
    ]


def _run(cmd: list[str]) -> subprocess.CompletedProcess:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1"}
    return subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S, env=env)


def test_two_process_gloo_ddp_matches_one_process(tmp_path):
    write_scenes(tmp_path / "scenes", range(8))
    ddp = _run(
        [
            sys.executable,
            "-m",
            "torch.distributed.run",
            "--standalone",
            "--nproc_per_node=2",
            "-m",
            "densetnt",
            *_train_args(tmp_path, "ddp"),
        ]
    )
    assert ddp.returncode == 0, ddp.stderr[-3000:]
    assert "2 x cpu" in ddp.stderr
    one = _run([sys.executable, "-m", "densetnt", *_train_args(tmp_path, "one")])
    assert one.returncode == 0, one.stderr[-3000:]
    a, b = load_checkpoint(tmp_path / "ddp" / LAST), load_checkpoint(tmp_path / "one" / LAST)
    assert a["step"] == b["step"] == 2  # 8 samples, global batch 4 (2 per rank)
    assert a["metrics"]["samples_per_s"] > 0
    # SGD (Adam would turn float noise in near-zero gradients into full +-lr steps): the same samples per step,
    # so DDP's mean of two half-batch gradients must reproduce the full-batch run
    diff = max(float((b["model"][k] - a["model"][k]).abs().max()) for k in a["model"])
    init = torch.manual_seed(0) and DenseTNT(ModelConfig(hidden_size=16))
    moved = max(float((b["model"][k] - v).abs().max()) for k, v in init.state_dict().items())
    assert moved > 1e-3 and diff < 1e-6, (moved, diff)
