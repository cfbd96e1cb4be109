"""Two gloo ranks under torchrun stream Waymo TFRecords (no cache, no preprocessing), checkpoint every N steps,
and a run SIGKILLed mid-epoch resumes to exactly the weights of the uninterrupted run. One process trains in bf16
and stops at --max-steps with a checkpoint it resumes from."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import torch

from densetnt.train.checkpoint import LAST, load_checkpoint
from densetnt.train.trainer import KILL_AT_STEP_ENV
from tests.conftest import timeout_s
from tests.train.streams import write_tfrecords

TORCHRUN = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2"]
RECIPE = [
    "--epochs",
    "2",
    "--batch-size",
    "4",
    "--workers",
    "1",
    *("--set", "model.hidden_size=16", "--set", "model.subgraph_depth=1", "--set", "data.train_max_goals=64"),
    *("--set", "max_val_scenes=0", "--set", "log_every_steps=1", "--set", "optim.lr_step_epochs=1"),
    *("--set", "data.shuffle_buffer_scenes=2"),
]


def _run(cmd: list[str], env_extra: dict | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1", **(env_extra or {})}
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s(600), env=env)


def _train(tfrecords, out, *extra: str, ranks: bool = True, env_extra: dict | None = None):
    launcher = TORCHRUN if ranks else [sys.executable]
    cmd = [*launcher, "-m", "densetnt", "train", "--train-dir", str(tfrecords), "-o", str(out), *RECIPE, *extra]
    return _run(cmd, env_extra)


def test_sigkill_mid_epoch_under_two_ranks_resumes_exactly(tmp_path):
    write_tfrecords(tmp_path / "tf", files=4, per_file=3)
    straight = _train(tmp_path / "tf", tmp_path / "straight")
    assert straight.returncode == 0, straight.stderr[-3000:]
    assert "4 inputs streamed, 2 x cpu" in straight.stderr
    assert not (tmp_path / "straight" / "cache").exists()  # nothing was preprocessed
    a = load_checkpoint(tmp_path / "straight" / LAST)
    log = [json.loads(line) for line in (tmp_path / "straight" / "log.jsonl").read_text().splitlines()]
    per_epoch = next(r["step"] for r in log if r["event"] == "epoch")
    assert per_epoch >= 6 and a["mid_epoch"] is None

    # checkpoints every 3 steps; killed at step 5 of the first epoch -> resumes from step 3, mid-epoch
    killed = _train(tmp_path / "tf", tmp_path / "killed", "--checkpoint-every", "3", env_extra={KILL_AT_STEP_ENV: "5"})
    assert killed.returncode != 0
    saved = load_checkpoint(tmp_path / "killed" / LAST)
    assert saved["step"] == 3 and saved["epoch"] == 0 and len(saved["mid_epoch"]) == 2
    resumed = _train(tmp_path / "tf", tmp_path / "killed", "--resume")
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    b = load_checkpoint(tmp_path / "killed" / LAST)
    assert (a["epoch"], a["step"]) == (b["epoch"], b["step"]) and a["epoch"] == 2  # epochs differ in steps
    assert a["metrics"]["train_loss"] == b["metrics"]["train_loss"]
    for k in a["model"]:
        assert torch.equal(a["model"][k], b["model"][k]), k


def test_bf16_stops_at_max_steps_and_resumes_past_them(tmp_path):
    write_tfrecords(tmp_path / "tf", files=2, per_file=2, first_seed=50)
    out = tmp_path / "run"
    first = _train(tmp_path / "tf", out, "--precision", "bf16", "--max-steps", "2", ranks=False)
    assert first.returncode == 0, first.stderr[-3000:]
    doc = load_checkpoint(out / LAST)
    assert doc["step"] == 2 and doc["epoch"] == 0 and doc["mid_epoch"] is not None
    assert doc["config"]["precision"] == "bf16"
    assert all(v.dtype == torch.float32 and torch.isfinite(v).all() for v in doc["model"].values())
    losses = [json.loads(line)["loss"] for line in (out / "log.jsonl").read_text().splitlines() if '"train"' in line]
    assert len(losses) == 2 and all(math.isfinite(x) for x in losses)
    more = _train(tmp_path / "tf", out, "--resume", "--max-steps", "3", ranks=False)
    assert more.returncode == 0, more.stderr[-3000:]
    assert load_checkpoint(out / LAST)["step"] == 3


def test_resuming_mid_epoch_with_another_world_size_is_refused(tmp_path):
    write_tfrecords(tmp_path / "tf", files=2, per_file=2, first_seed=60)
    out = tmp_path / "run"
    assert _train(tmp_path / "tf", out, "--max-steps", "1", ranks=False).returncode == 0
    res = _train(tmp_path / "tf", out, "--resume")
    assert res.returncode != 0
    assert "saved mid-epoch by 1 ranks; resume it with as many" in res.stderr
