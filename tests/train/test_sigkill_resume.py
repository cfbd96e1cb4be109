"""A training process killed with SIGKILL in the middle of an epoch resumes from its last checkpoint and ends
with exactly the weights of an uninterrupted run with the same seed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import torch

from densetnt.train.checkpoint import LAST, load_checkpoint
from tests.train.scenes import write_scenes

ARGS = ["--epochs", "3", "--batch-size", "2", "--seed", "3", "--set", "model.hidden_size=16",
        "--set", "micro_batch_size=1", "--set", "max_val_scenes=0", "--set", "log_every_steps=1",
        "--set", "optim.lr_step_epochs=1", "--set", "data.num_workers=0"]


def _train(tmp_path, out: str, *extra: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "densetnt", "train", "--train-dir", str(tmp_path / "train"),
           "--cache-dir", str(tmp_path / "cache"), "-o", str(tmp_path / out), *ARGS, *extra]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)


def _in_second_epoch(log_path) -> bool:
    if not log_path.is_file():
        return False
    for line in log_path.read_text().splitlines():
        rec = json.loads(line) if line.strip().endswith("}") else {}
        if rec.get("event") == "train" and rec.get("epoch") == 1:
            return True
    return False


def test_sigkill_mid_epoch_then_resume_gives_the_uninterrupted_weights(tmp_path):
    write_scenes(tmp_path / "train", range(16))
    straight = _train(tmp_path, "straight")
    assert straight.wait(timeout=300) == 0, straight.stderr.read()

    victim = _train(tmp_path, "killed")
    deadline = time.time() + 300
    while not _in_second_epoch(tmp_path / "killed" / "log.jsonl"):
        assert victim.poll() is None, "training finished before it could be killed"
        assert time.time() < deadline
        time.sleep(0.01)
    victim.send_signal(signal.SIGKILL)
    victim.wait(timeout=60)
    interrupted = load_checkpoint(tmp_path / "killed" / LAST)
    assert interrupted["epoch"] == 1  # killed inside the second epoch: only the first one was saved

    resumed = _train(tmp_path, "killed", "--resume")
    assert resumed.wait(timeout=300) == 0, resumed.stderr.read()
    a, b = load_checkpoint(tmp_path / "straight" / LAST), load_checkpoint(tmp_path / "killed" / LAST)
    assert a["epoch"] == b["epoch"] == 3 and a["step"] == b["step"]
    for k in a["model"]:
        assert torch.equal(a["model"][k], b["model"][k]), k
