"""``densetnt train`` then ``densetnt eval`` on hand-made scene files, through click, with the runtime pipeline."""

from __future__ import annotations

import json
import math

from click.testing import CliRunner

from densetnt.commands.evaluate import command as eval_command
from densetnt.commands.train import command as train_command
from tests.train.scenes import write_scenes


def test_train_then_eval(tmp_path):
    write_scenes(tmp_path / "train", range(4))
    write_scenes(tmp_path / "val", [20, 21])
    out = tmp_path / "run"
    args = ["--agent-type", "vehicle", "--train-dir", str(tmp_path / "train"), "--val-dir", str(tmp_path / "val"),
            "-o", str(out), "--epochs", "1", "--batch-size", "2", "--set", "model.hidden_size=16",
            "--set", "max_val_scenes=1", "--set", "decode.goals_per_stage=3", "--set", "decode.k=3"]
    res = CliRunner().invoke(train_command, args, catch_exceptions=False)
    assert res.exit_code == 0, res.output
    record = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()][-1]
    assert record["event"] == "epoch" and record["val_targets_decoded"] == 1
    assert math.isfinite(record["val_minFDE@8s"]) and math.isfinite(record["val_loss"])
    for name in ("checkpoint.pt", "best.pt", "config.yaml", "loss.png"):
        assert (out / name).exists(), name
    report = tmp_path / "metrics.json"
    res = CliRunner().invoke(eval_command, [str(out / "checkpoint.pt"), str(tmp_path / "val"), "-o", str(report),
                                            "--goals-per-stage", "3", "--k", "3"], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    doc = json.loads(report.read_text())
    assert doc["targets"] == 2 and doc["decode"]["k"] == 3
    for key in ("minADE@3s", "minFDE@8s", "MR@5s", "mAP", "minADE"):
        assert key in doc["metrics"]
    assert 0.0 <= doc["metrics"]["MR@8s"] <= 1.0


def test_train_rejects_a_missing_agent_folder(tmp_path):
    res = CliRunner().invoke(train_command, ["--resume", "-o", str(tmp_path / "nothing")])
    assert res.exit_code != 0 and "no such checkpoint" in res.output
