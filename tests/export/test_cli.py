"""``densetnt export CHECKPOINT -o BUNDLE``: a saved checkpoint to a checked float32 bundle, through the
``densetnt`` command line."""

from __future__ import annotations

import json

import numpy as np
import onnx
import pytest
import torch
from click.testing import CliRunner

from densetnt.cli import main
from densetnt.convert import convert_file
from densetnt.model import ModelConfig
from densetnt.train.checkpoint import save_checkpoint
from densetnt.train.config import TrainConfig
from densetnt_export.manifest import model_id
from densetnt_rt.predictor import Predictor
from densetnt_rt.scene import load_scene
from tests.export.conftest import WAYMO_FILE, reuse_graphs, tiny_model


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """A checkpoint of the session's tiny model (same seed, same weights), with decode overrides."""
    model = tiny_model()
    cfg = TrainConfig.from_dict({"model": ModelConfig(hidden_size=16).to_dict(), "decode": {"k": 4}})
    opt = torch.optim.Adam(model.parameters())
    path = tmp_path_factory.mktemp("ckpt") / "checkpoint.pt"
    save_checkpoint(path, cfg, model, opt, torch.optim.lr_scheduler.StepLR(opt, 5), epoch=2, step=10)
    return path, model


def test_bad_inputs_are_one_line_errors(checkpoint, tmp_path):
    runner = CliRunner()
    res = runner.invoke(main, ["export", str(checkpoint[0]), "-o", str(tmp_path / "b"), "--quantize", "int8"])
    assert res.exit_code == 2 and "No such option '--quantize'" in res.output  # int8 does not pay: no such export
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    res = runner.invoke(main, ["export", str(bad), "-o", str(tmp_path / "b")])
    assert res.exit_code == 1 and "not a readable checkpoint" in res.output
    assert not (tmp_path / "b").exists()


def test_export_from_a_checkpoint_writes_a_checked_bundle(checkpoint, bundle, tmp_path, monkeypatch):
    """The whole command; the graphs the session fixture exported from identical weights stand in for the
    (slow, separately tested) dynamo export."""
    if not WAYMO_FILE.is_file():
        pytest.skip(f"recorded Waymo scene not found at {WAYMO_FILE}")
    path, model = checkpoint
    assert model_id(model) == json.loads((bundle / "model.json").read_text())["model_id"]
    workers = reuse_graphs(monkeypatch, bundle)
    held = tmp_path / "held"
    assert convert_file("waymo", WAYMO_FILE, held, ".json.gz").error is None
    out = tmp_path / "vehicle"
    res = CliRunner().invoke(
        main,
        ["export", str(path), "-o", str(out), "--scenes", str(held), "--goals-per-stage", "4", "--workers", "2"],
    )
    assert res.exit_code == 0, res.output
    assert workers == [2]
    assert "exported encoder with the dynamo exporter" in res.output and "(float32)" in res.output
    doc = json.loads((out / "model.json").read_text())
    assert doc["precision"] == "float32" and doc["model_id"] == model_id(model) and "quantization" not in doc
    assert (doc["decode"]["k"], doc["decode"]["goals_per_stage"]) == (4, 4)  # checkpoint's decode + the CLI's
    assert doc["source"]["epoch"] == 2 and len(doc["source"]["sha256"]) == 64
    assert doc["parity"]["max_abs_diff"]["log_probs"] <= 1e-4 and doc["parity"]["max_abs_diff"]["trajectories"] <= 1e-3
    held_name = next(held.iterdir()).name
    assert any(held_name in str(d) for d in doc["parity"]["decoded"]), doc["parity"]["decoded"]  # --scenes checked
    props = {p.key: p.value for p in onnx.load(str(out / "encoder.onnx")).metadata_props}
    assert props["densetnt.precision"] == "float32"
    assert sorted(p.name for p in out.iterdir()) == [
        "completer.onnx",
        "encoder.onnx",
        "goal_scorer.onnx",
        "model.json",
        "weights.npz",
    ]
    scene = load_scene(next(held.iterdir()))
    for p in Predictor.load(out).predict(scene):
        assert p.trajectories.shape == (4, 80, 2) and np.isfinite(p.trajectories).all()
        assert p.probabilities.sum() == pytest.approx(1.0)


def test_a_bundle_folder_is_exported_again_with_its_own_weights_and_configs(bundle, tmp_path, monkeypatch):
    """``densetnt export BUNDLE_DIR``: the same model id, weights and decode settings, the bundle it came from in
    ``source``; the graphs the session fixture exported stand in for the dynamo export, as above."""
    workers = reuse_graphs(monkeypatch, bundle)
    out = tmp_path / "again"
    res = CliRunner().invoke(main, ["export", str(bundle), "-o", str(out), "--goals-per-stage", "5"])
    assert res.exit_code == 0, res.output
    assert workers == [None]  # the default: one per core
    old, new = (json.loads((d / "model.json").read_text()) for d in (bundle, out))
    assert new["model_id"] == old["model_id"] and new["weights"]["sha256"] == old["weights"]["sha256"]
    assert new["decode"] == {**old["decode"], "goals_per_stage": 5} and new["goals"] == old["goals"]
    assert new["source"]["bundle"] == {"model_id": old["model_id"]}
    bad = tmp_path / "empty"
    bad.mkdir()
    res = CliRunner().invoke(main, ["export", str(bad), "-o", str(tmp_path / "x")])
    assert res.exit_code == 1 and "model.json" in res.output and not (tmp_path / "x").exists()
