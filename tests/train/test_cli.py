"""``densetnt train`` then ``densetnt eval`` on hand-made scene files, through click, with the runtime pipeline."""

from __future__ import annotations

import json
import math

from click.testing import CliRunner

from densetnt.cli import main as densetnt_cli
from densetnt.commands.evaluate import command as eval_command
from densetnt.commands.train import command as train_command
from tests.train.scenes import write_scenes


def test_train_then_eval(tmp_path):
    write_scenes(tmp_path / "train", range(4))
    write_scenes(tmp_path / "val", [20, 21])
    out = tmp_path / "run"
    args = [
        "--agent-type",
        "vehicle",
        "--train-dir",
        str(tmp_path / "train"),
        "--val-dir",
        str(tmp_path / "val"),
        "-o",
        str(out),
        "--epochs",
        "1",
        "--batch-size",
        "2",
        "--set",
        "model.hidden_size=16",
        "--set",
        "max_val_scenes=1",
        "--set",
        "decode.goals_per_stage=3",
        "--set",
        "decode.k=3",
    ]
    res = CliRunner().invoke(train_command, args, catch_exceptions=False)
    assert res.exit_code == 0, res.output
    record = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()][-1]
    assert record["event"] == "epoch" and record["val_targets_decoded"] == 1
    assert math.isfinite(record["val_minFDE@8s"]) and math.isfinite(record["val_loss"])
    for name in ("checkpoint.pt", "best.pt", "config.yaml", "loss.png"):
        assert (out / name).exists(), name
    report = tmp_path / "metrics.json"
    res = CliRunner().invoke(
        eval_command,
        [
            str(out / "checkpoint.pt"),
            "--data",
            str(tmp_path / "val"),
            "-o",
            str(report),
            "--goals-per-stage",
            "3",
            "--k",
            "3",
        ],
        catch_exceptions=False,
    )
    assert res.exit_code == 0, res.output
    doc = json.loads(report.read_text())
    assert doc["backend"] == "torch" and doc["targets"] == {"vehicle": 2} and doc["decode"]["vehicle"]["k"] == 3
    row = doc["metrics"]["vehicle"]
    for key in ("minADE@3s", "minFDE@8s", "MR@5s", "mAP", "minADE"):
        assert key in row and key in res.output
    assert 0.0 <= row["MR@8s"] <= 1.0 and doc["metrics"]["all"]["minFDE@8s"] == row["minFDE@8s"]

    # the exported bundle gives the same numbers through onnxruntime, up to the export tolerance; `densetnt
    # export` is the densetnt-export package's command, registered through its entry point
    bundle = tmp_path / "bundle"
    res = CliRunner().invoke(
        densetnt_cli,
        [
            "export",
            str(out / "checkpoint.pt"),
            "-o",
            str(bundle),
            "--scenes",
            str(tmp_path / "val"),
            "--k",
            "3",
            "--goals-per-stage",
            "3",
        ],
        catch_exceptions=False,
    )
    assert res.exit_code == 0, res.output
    report_ort = tmp_path / "metrics_ort.json"
    res = CliRunner().invoke(
        eval_command, [str(bundle), "--data", str(tmp_path / "val"), "-o", str(report_ort)], catch_exceptions=False
    )
    assert res.exit_code == 0, res.output
    doc_ort = json.loads(report_ort.read_text())
    assert doc_ort["backend"] == "onnxruntime" and doc_ort["targets"] == {"vehicle": 2}
    for key in ("minADE@3s", "minFDE@8s", "minADE"):
        assert abs(doc_ort["metrics"]["vehicle"][key] - row[key]) < 1e-3 * max(1.0, abs(row[key])), key


def test_eval_refuses_a_type_the_model_lacks(tmp_path):
    write_scenes(tmp_path / "val", [20])
    out = tmp_path / "run"
    res = CliRunner().invoke(
        train_command,
        [
            "--agent-type",
            "vehicle",
            "--train-dir",
            str(tmp_path / "val"),
            "-o",
            str(out),
            "--epochs",
            "1",
            "--batch-size",
            "1",
            "--set",
            "model.hidden_size=16",
            "--set",
            "max_val_scenes=0",
        ],
    )
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(
        eval_command, [str(out / "checkpoint.pt"), "--data", str(tmp_path / "val"), "--agent-type", "cyclist"]
    )
    assert res.exit_code != 0 and "has no cyclist model" in res.output


def test_train_rejects_a_missing_agent_folder(tmp_path):
    res = CliRunner().invoke(train_command, ["--resume", "-o", str(tmp_path / "nothing")])
    assert res.exit_code != 0 and "no such checkpoint" in res.output


def test_the_shared_goal_context_recipe_trains_and_validates(tmp_path):
    """recipes.SHARED_GOAL_CONTEXT (scene encoder, shared goal context, scene lattice, map context) through `densetnt train`:
    one epoch, validation decoded by the runtime pipeline on the torch backend, the config stored."""
    from densetnt.train.recipes import SHARED_GOAL_CONTEXT

    write_scenes(tmp_path / "train", range(3))
    write_scenes(tmp_path / "val", [20])
    out = tmp_path / "run"
    sets = [*SHARED_GOAL_CONTEXT, "model.hidden_size=16", "model.subgraph_depth=1", "max_val_scenes=1"]
    sets += ["decode.goals_per_stage=3", "decode.k=3"]
    args = ["--agent-type", "vehicle", "--train-dir", str(tmp_path / "train"), "--val-dir", str(tmp_path / "val")]
    args += ["-o", str(out), "--epochs", "1", "--batch-size", "2", *[a for s in sets for a in ("--set", s)]]
    res = CliRunner().invoke(train_command, args, catch_exceptions=False)
    assert res.exit_code == 0, res.output
    record = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()][-1]
    assert record["val_targets_decoded"] == 1 and math.isfinite(record["val_minFDE@8s"])
    config = (out / "config.yaml").read_text()
    assert "goal_context: shared" in config and "lattice: scene" in config and "goal_radius_m: 12.0" in config
    assert "map_context: map" in config
