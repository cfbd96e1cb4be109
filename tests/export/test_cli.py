"""``densetnt export CHECKPOINT -o BUNDLE --quantize int8``: a saved checkpoint to an int8 bundle whose metric
change on held-back scenes is recorded in model.json."""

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
from densetnt_export.onnx_export import ExportedGraph
from densetnt_rt.predictor import Predictor
from densetnt_rt.scene import load_scene
from tests.export.conftest import WAYMO_FILE, tiny_model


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
    assert res.exit_code == 2 and "--holdout" in res.output
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    res = runner.invoke(main, ["export", str(bad), "-o", str(tmp_path / "b")])
    assert res.exit_code == 1 and "not a readable checkpoint" in res.output
    assert not (tmp_path / "b").exists()


def test_int8_export_from_a_checkpoint_records_the_holdout_metric_change(checkpoint, bundle, tmp_path, monkeypatch):
    """The whole command; the graphs the session fixture exported from identical weights stand in for the
    (slow, separately tested) dynamo export."""
    import densetnt_export.bundle as b

    if not WAYMO_FILE.is_file():
        pytest.skip(f"recorded Waymo scene not found at {WAYMO_FILE}")
    path, model = checkpoint
    assert model_id(model) == json.loads((bundle / "model.json").read_text())["model_id"]
    monkeypatch.setattr(
        b,
        "export_graph",
        lambda module, sig, opset, exporter: ExportedGraph(
            sig.name, onnx.load(str(bundle / f"{sig.name}.onnx")), "dynamo", 0.0
        ),
    )
    held = tmp_path / "held"
    assert convert_file("waymo", WAYMO_FILE, held, ".json.gz").error is None
    out = tmp_path / "vehicle"
    res = CliRunner().invoke(
        main,
        ["export", str(path), "-o", str(out), "--quantize", "int8", "--holdout", str(held), "--goals-per-stage", "4"],
    )
    assert res.exit_code == 0, res.output
    assert "exported encoder with the dynamo exporter" in res.output and "int8 minFDE" in res.output
    doc = json.loads((out / "model.json").read_text())
    assert doc["precision"] == "int8" and doc["model_id"] == model_id(model)
    assert (doc["decode"]["k"], doc["decode"]["goals_per_stage"]) == (4, 4)  # checkpoint's decode + the CLI's
    assert doc["source"]["epoch"] == 2 and len(doc["source"]["sha256"]) == 64
    q = doc["quantization"]
    assert q["holdout"] == {"scenes": 1, "targets": 2, "agent_type": "vehicle"}
    assert set(q["metrics"]) >= {"minADE@8s", "minFDE@8s", "MR@8s", "minFDE"}
    for row in q["metrics"].values():
        if row["float32"] is not None and row["int8"] is not None:
            assert row["delta"] == pytest.approx(row["int8"] - row["float32"])
    assert q["graphs"]["encoder"]["quantized_nodes"]  # some weights really are int8
    assert q["float32_parity"]["max_abs_diff"]["log_probs"] <= 1e-4
    assert doc["parity"]["max_abs_diff"]["trajectories"] > 1e-6  # the shipped int8 graphs differ from torch: recorded
    props = {p.key: p.value for p in onnx.load(str(out / "encoder.onnx")).metadata_props}
    assert props["densetnt.precision"] == "int8"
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
