"""Polyline frames and the scene row: a polyline's vectors do not depend on the target, every target of the row
reads exactly its own polylines and poses, and a scene model's target context equals the per-target one."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from densetnt.model import DenseTNT, ModelConfig, TorchBackend
from densetnt_rt.pipeline import encode_rows, encode_scene
from densetnt_rt.scene import load_scene
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene, vectorise_targets
from densetnt_rt.vectorise import features as F
from densetnt_rt.vectorise.scene_row import scene_row
from tests.scenes import straight_road_scene

EXAMPLES = sorted(__import__("pathlib").Path("runtime/densetnt_rt/examples").glob("*.json.gz"))
POLY = VectoriserConfig(frame="polyline", submap_horizon_s=8.0)


def test_the_target_polyline_in_its_own_frame_is_the_target_frame():
    scene = straight_road_scene(heading_rad=0.7, offset=(300.0, -20.0))
    prep = prepare_scene(scene, VectoriserConfig())
    a = vectorise_targets(prep, prep.target_ids)
    b = vectorise_targets(prepare_scene(scene, replace(VectoriserConfig(), frame="polyline")), prep.target_ids)
    own_a, own_b = a.vectors[0, 0].copy(), b.vectors[0, 0]
    own_a[:, F.IS_TARGET] = 0.0  # a scene row flags no target
    np.testing.assert_allclose(own_a, own_b, atol=1e-4)
    np.testing.assert_allclose(a.poses[0, 0], [0.0, 0.0, 0.0, 1.0], atol=1e-6)  # at the origin, heading +y


def test_a_polyline_has_the_same_vectors_for_every_target():
    scene = load_scene(EXAMPLES[0]).observed()
    prep = prepare_scene(scene, POLY)
    vb = vectorise_targets(prep, prep.target_ids)
    row = scene_row(prep, prep.target_ids)
    assert len(row.rows) == vb.size >= 2
    for b in range(vb.size):
        one = vb.row(b)
        np.testing.assert_allclose(row.vectors[0, row.rows[b]], one.vectors[0], atol=2e-4)
        np.testing.assert_array_equal(row.vector_mask[0, row.rows[b]], one.vector_mask[0])
        np.testing.assert_allclose(row.poses[b], one.poses[0], atol=1e-4)
    assert row.vectors.shape[1] == len(np.unique(np.concatenate(row.rows)))  # the union, each polyline once
    assert row.vectors.shape[1] < sum(len(r) for r in row.rows)  # the submaps overlap: shared work


@pytest.mark.parametrize("path", EXAMPLES[:2])
def test_a_scene_encoding_gives_every_target_its_own_context(path):
    torch.manual_seed(0)
    model = DenseTNT(ModelConfig(hidden_size=16, subgraph_depth=1, encoder="scene", global_radius_m=50.0))
    backend = TorchBackend(model)
    scene = load_scene(path).observed()
    prep = prepare_scene(scene, POLY)
    shared = encode_scene(backend, scene_row(prep, prep.target_ids))
    alone = encode_rows(backend, vectorise_targets(prep, prep.target_ids))
    for s, a in zip(shared, alone):
        assert s.feats.shape == a.feats.shape
        # the target sits 50 m or more inside its submap: the 50 m global graph sees the same keys in both
        np.testing.assert_allclose(s.ctx, a.ctx, atol=1e-4)
        np.testing.assert_allclose(s.feats[..., -4:], a.feats[..., -4:], atol=1e-4)  # its own frame's poses


def test_cutting_each_call_to_the_elements_near_its_goals_changes_nothing():
    from dataclasses import replace as dc_replace

    from densetnt.train.config import DataConfig
    from densetnt.train.evaluation import torch_predictor
    from densetnt_rt.pipeline import DecodeConfig

    torch.manual_seed(0)
    cfg = ModelConfig(hidden_size=16, subgraph_depth=1, encoder="scene", global_radius_m=50.0, goal_radius_m=20.0)
    model = DenseTNT(cfg)
    data = DataConfig(vectoriser=POLY)
    cut = torch_predictor(model, data, DecodeConfig())
    whole = torch_predictor(model, data, DecodeConfig())
    whole.models["vehicle"] = dc_replace(whole.models["vehicle"], goal_radius_m=0.0)
    scene = load_scene(EXAMPLES[0])
    for a, b in zip(cut.predict(scene), whole.predict(scene)):
        np.testing.assert_allclose(a.trajectories, b.trajectories, atol=1e-3)
        np.testing.assert_allclose(a.probabilities, b.probabilities, atol=1e-5)


def test_one_call_per_stage_for_every_target_predicts_the_same():
    from densetnt.train.config import DataConfig
    from densetnt.train.evaluation import torch_predictor
    from densetnt_rt.pipeline import DecodeConfig

    torch.manual_seed(0)
    cfg = ModelConfig(hidden_size=16, subgraph_depth=1, encoder="scene", global_radius_m=50.0, goal_radius_m=20.0)
    predictor = torch_predictor(DenseTNT(cfg), DataConfig(vectoriser=POLY), DecodeConfig())
    scene = load_scene(EXAMPLES[0])
    alone = predictor.predict(scene)
    predictor.batched = True
    together = predictor.predict(scene)
    assert len(together) >= 2
    for a, b in zip(alone, together):
        np.testing.assert_allclose(a.trajectories, b.trajectories, atol=1e-3)
        np.testing.assert_allclose(a.probabilities, b.probabilities, atol=1e-5)
