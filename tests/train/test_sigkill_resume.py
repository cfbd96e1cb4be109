"""A training process killed with SIGKILL in the middle of an epoch resumes from its last checkpoint (the epoch's
start, or with --checkpoint-every the last step checkpoint inside the epoch) and ends with exactly the weights of an
uninterrupted run with the same seed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import torch

from densetnt.train.checkpoint import LAST, load_checkpoint
from densetnt.train.trainer import KILL_AT_STEP_ENV
from tests.conftest import timeout_s
from tests.train.scenes import write_scenes

ARGS = [
    "--epochs",
    "3",
    "--batch-size",
    "2",
    "--seed",
    "3",
    "--set",
    "model.hidden_size=16",
    "--set",
    "micro_batch_size=1",
    "--set",
    "max_val_scenes=0",
    "--set",
    "log_every_steps=1",
    "--set",
    "optim.lr_step_epochs=1",
    "--set",
    "data.num_workers=0",
]


def _train(tmp_path, out: str, *extra: str, env_extra: dict | None = None) -> subprocess.Popen:
    cmd = [
        sys.executable,
        "-m",
        "densetnt",
        "train",
        "--train-dir",
        str(tmp_path / "train"),
        "--cache-dir",
        str(tmp_path / "cache"),
        "-o",
        str(tmp_path / out),
        *ARGS,
        *extra,
    ]
    env = {**os.environ, "OMP_NUM_THREADS": "1", **(env_extra or {})}
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)


def _steps_per_epoch(log_path) -> int:
    epochs = [json.loads(line) for line in log_path.read_text().splitlines() if '"event": "epoch"' in line]
    return int(epochs[0]["step"])


def test_sigkill_mid_epoch_then_resume_gives_the_uninterrupted_weights(tmp_path):
    write_scenes(tmp_path / "train", range(16))
    straight = _train(tmp_path, "straight")
    assert straight.wait(timeout=timeout_s(600)) == 0, straight.stderr.read()
    per_epoch = _steps_per_epoch(tmp_path / "straight" / "log.jsonl")
    assert per_epoch >= 4

    # killed by the trainer's fault-injection hook halfway through the second epoch: a step, not a clock time
    victim = _train(tmp_path, "killed", env_extra={KILL_AT_STEP_ENV: str(per_epoch + per_epoch // 2)})
    assert victim.wait(timeout=timeout_s(600)) == -signal.SIGKILL, victim.stderr.read()
    interrupted = load_checkpoint(tmp_path / "killed" / LAST)
    assert interrupted["epoch"] == 1 and interrupted["step"] == per_epoch  # only the first epoch was saved

    resumed = _train(tmp_path, "killed", "--resume")
    assert resumed.wait(timeout=timeout_s(600)) == 0, resumed.stderr.read()
    a, b = load_checkpoint(tmp_path / "straight" / LAST), load_checkpoint(tmp_path / "killed" / LAST)
    assert a["epoch"] == b["epoch"] == 3 and a["step"] == b["step"]
    for k in a["model"]:
        assert torch.equal(a["model"][k], b["model"][k]), k

    # with step checkpoints the same kill loses at most 2 steps: the run resumes inside the second epoch
    kill_at = per_epoch + per_epoch // 2 + 1
    victim = _train(tmp_path, "steps", "--checkpoint-every", "2", env_extra={KILL_AT_STEP_ENV: str(kill_at)})
    assert victim.wait(timeout=timeout_s(600)) == -signal.SIGKILL, victim.stderr.read()
    saved = load_checkpoint(tmp_path / "steps" / LAST)
    assert saved["epoch"] == 1 and saved["step"] == kill_at - kill_at % 2 and saved["mid_epoch"]
    resumed = _train(tmp_path, "steps", "--resume")
    assert resumed.wait(timeout=timeout_s(600)) == 0, resumed.stderr.read()
    # the resumed epoch's bar goes on from the saved position and ends full, not short by what came before
    last_line = [ln for ln in resumed.stderr.read().splitlines() if ln.startswith("epoch 2/3 ")][-1]
    count, total = last_line.split()[2].split("/")
    assert count == total, last_line
    c = load_checkpoint(tmp_path / "steps" / LAST)
    assert (c["epoch"], c["step"], c["metrics"]["train_loss"]) == (3, a["step"], a["metrics"]["train_loss"])
    for k in a["model"]:
        assert torch.equal(a["model"][k], c["model"][k]), k
