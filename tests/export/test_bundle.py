"""The exported bundle: ONNX checker, model.json fields and graph metadata, loading by the runtime Predictor."""

from __future__ import annotations

import json
import os

import numpy as np
import onnx
import pytest

from densetnt_export.bundle import export_bundle
from densetnt_export.config import BundleConfig
from densetnt_export.manifest import model_id
from densetnt_export.parity import ParityError
from densetnt_rt.model.manifest import BUNDLE_SCHEMA, GRAPHS, read_manifest, sha256_file
from densetnt_rt.predictor import Predictor
from tests.export.conftest import SCENE_CFG, reuse_graphs, tiny_model
from tests.scenes import straight_road_scene


def test_every_graph_passes_the_onnx_checker_with_full_shape_inference(bundle):
    for name in GRAPHS:
        onnx.checker.check_model(str(bundle / f"{name}.onnx"), full_check=True)


def test_model_json_records_configs_signatures_hashes_and_parity(bundle, model):
    doc = json.loads((bundle / "model.json").read_text())
    m = read_manifest(bundle / "model.json")
    assert doc["schema"] == BUNDLE_SCHEMA and m.agent_type == "vehicle" and doc["precision"] == "float32"
    assert (m.dt_s, m.horizons_s, m.future_steps) == (0.1, (3.0, 5.0, 8.0), 80)
    assert doc["model"]["hidden_size"] == 16 and doc["model_id"] == model_id(model)
    d = doc["decode"]
    assert (d["goals_per_stage"], d["k"], d["nms_radius_m"], d["set_nms_radius_m"]) == (6, 6, [2.0, 3.6, 6.0], 3.0)
    assert list(doc["graphs"]) == list(GRAPHS)
    enc = doc["graphs"]["encoder"]
    assert enc["opset"] >= 18 and enc["exporter"] == "dynamo"
    assert [i["shape"] for i in enc["inputs"]] == [["B", "P", "V", 30], ["B", "P", "V"], ["B", "P"]]
    assert doc["graphs"]["goal_scorer"]["outputs"] == [
        {"name": "log_probs", "dtype": "float32", "shape": ["B", "M", "G"]}
    ]
    assert doc["graphs"]["completer"]["outputs"][0]["shape"] == ["B", "Z", 80, 2]
    for name in GRAPHS:
        assert doc["graphs"][name]["sha256"] == sha256_file(bundle / f"{name}.onnx")
    tol = doc["parity"]["tolerances"]
    diffs = doc["parity"]["max_abs_diff"]
    assert set(diffs) == {"element_features", "target_context", "log_probs", "trajectories"}
    assert 0 < diffs["log_probs"] <= tol["log_probs"] == 1e-4 and 0 < diffs["trajectories"] <= 1e-3
    assert {d["scene"] for d in doc["parity"]["decoded"]} >= {"straight", "probe_straight", "probe_crossing"}
    assert all(d["same_goals"] for d in doc["parity"]["decoded"]), "both backends decode to the same goals"


def test_each_graph_carries_the_manifest_identifiers_in_its_metadata(bundle):
    doc = json.loads((bundle / "model.json").read_text())
    for name in GRAPHS:
        props = {p.key: p.value for p in onnx.load(str(bundle / f"{name}.onnx")).metadata_props}
        assert props["densetnt.schema"] == doc["schema"] and props["densetnt.graph"] == name
        assert props["densetnt.model_id"] == doc["model_id"] and props["densetnt.agent_type"] == "vehicle"
        assert props["densetnt.version"] == doc["producer"]["densetnt"]


def test_the_predictor_loads_the_bundle_and_returns_k_normalised_modes(bundle, scenes):
    predictor = Predictor.load(bundle)
    for name, scene in scenes:
        preds = predictor.predict(scene, name)
        assert [p.track_id for p in preds] == list(scene.targets)
        for p in preds:
            assert p.probabilities.shape == (6,) and p.trajectories.shape == (6, 80, 2)
            assert p.probabilities.sum() == pytest.approx(1.0, abs=1e-9) and (p.probabilities >= 0).all()
            assert np.isfinite(p.trajectories).all() and np.isfinite(p.goals).all()


def test_a_bundle_is_never_overwritten_silently_and_no_temporary_folder_is_left(exported, tmp_path):
    out = tmp_path / "b"
    out.mkdir()
    with pytest.raises(FileExistsError, match="already exists"):
        export_bundle(tiny_model(), BundleConfig(), out)
    assert list(tmp_path.iterdir()) == [out] and list(out.iterdir()) == []
    assert [p.name for p in exported.path.parent.iterdir()] == [exported.path.name]
    assert sorted(p.name for p in exported.path.iterdir()) == sorted(
        [f"{g}.onnx" for g in GRAPHS] + ["model.json", "weights.npz"]
    )


def _reuse_graphs(bundle, monkeypatch):
    """The already exported graphs stand in for the (slow, separately tested) exporter."""
    import densetnt_export.bundle as b

    reuse_graphs(monkeypatch, bundle)
    monkeypatch.setattr(b, "probe_scenes", lambda: [])


def test_overwrite_swaps_the_old_bundle_out_and_removes_it(bundle, tmp_path, monkeypatch):
    _reuse_graphs(bundle, monkeypatch)
    out = tmp_path / "vehicle"
    out.mkdir()
    (out / "stale.txt").write_text("old bundle")
    res = export_bundle(tiny_model(), BundleConfig(), out, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["vehicle"]
    assert "stale.txt" not in {p.name for p in out.iterdir()}
    assert read_manifest(out / "model.json").agent_type == "vehicle" and res.path == out
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o777 & ~umask  # not the temporary folder's private 0o700
    assert {p.stat().st_mode & 0o777 for p in out.iterdir()} == {0o666 & ~umask}


def test_a_failed_check_leaves_nothing_behind(bundle, tmp_path, monkeypatch):
    """The graphs are written and checked in a temporary folder; a failure removes it."""
    import densetnt_export.bundle as b

    _reuse_graphs(bundle, monkeypatch)
    written = []

    def broken(torch_backend, ort_backend, *args, **kwargs):
        written.extend(sorted(p.name for p in ort_backend.manifest.folder.iterdir()))
        raise ParityError("boom")

    monkeypatch.setattr(b, "check_parity", broken)
    with pytest.raises(ParityError, match="boom"):
        export_bundle(tiny_model(), BundleConfig(), tmp_path / "b", scenes=[("s", straight_road_scene())])
    assert written == ["completer.onnx", "encoder.onnx", "goal_scorer.onnx", "model.json"]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("goal_context", ["target", "shared"])
def test_a_scene_encoder_model_exports_with_poses_and_predicts_as_torch(tmp_path, goal_context):
    """The scene encoder's graphs take the poses and E = H + 4 element columns; parity (synthetic calls and decoded
    scenes, each scorer call cut to the elements near its goals as deployed) holds, and the runtime loads it; with
    the paper's goal-to-map attention and with the shared goal context."""
    from dataclasses import replace

    import torch

    from densetnt.model import DenseTNT

    torch.manual_seed(0)
    cfg = replace(SCENE_CFG, goal_radius_m=25.0, goal_context=goal_context, goal_heads=2)
    bc = BundleConfig()
    bc = replace(bc, vectoriser=replace(bc.vectoriser, frame="polyline"))
    out = export_bundle(DenseTNT(cfg).eval(), bc, tmp_path / "b", scenes=[("straight", straight_road_scene())])
    doc = json.loads((out.path / "model.json").read_text())
    assert [i["name"] for i in doc["graphs"]["encoder"]["inputs"]][-1] == "poses"
    assert doc["graphs"]["goal_scorer"]["inputs"][3]["shape"] == ["B", "P", 20]
    assert doc["model"]["goal_radius_m"] == 25.0 and doc["vectoriser"]["frame"] == "polyline"
    assert doc["model"]["goal_context"] == goal_context
    predictor = Predictor.load(out.path)
    assert predictor.models["vehicle"].goal_radius_m == 25.0
    (pred,) = predictor.predict(straight_road_scene())
    assert np.isfinite(pred.trajectories).all()
