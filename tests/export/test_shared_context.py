"""A shared-goal-context bundle end to end: five graphs, the split calls equal the whole scorer, and the runtime's
scene cache (each cell's context computed once for all targets, in tiles) predicts what scoring every target's
call on its own does, while computing far fewer cells than the targets hold."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import torch

import densetnt_rt.predictor as predictor_module
from densetnt.model import DenseTNT, ModelConfig
from densetnt.synth import generate_scene
from densetnt_export.bundle import export_bundle
from densetnt_export.config import BundleConfig
from densetnt_export.inputs import synthetic_inputs
from densetnt_export.signature import graph_signatures
from densetnt_rt.model.manifest import SHARED_GRAPHS
from densetnt_rt.predictor import Predictor

CFG = ModelConfig(
    hidden_size=16,
    subgraph_depth=1,
    encoder="scene",
    global_radius_m=50.0,
    goal_radius_m=20.0,
    goal_context="shared",
)


@pytest.fixture(scope="module")
def shared_bundle(tmp_path_factory):
    torch.manual_seed(0)
    bc = BundleConfig()
    bc = replace(bc, vectoriser=replace(bc.vectoriser, frame="polyline"), goals=replace(bc.goals, lattice="scene"))
    return export_bundle(DenseTNT(CFG).eval(), bc, tmp_path_factory.mktemp("shared") / "b").path


def test_five_graphs_and_the_split_calls_equal_the_whole_scorer(shared_bundle) -> None:
    doc = json.loads((shared_bundle / "model.json").read_text())
    assert set(doc["graphs"]) == {"encoder", "goal_scorer", "completer", *SHARED_GRAPHS}
    backend = Predictor.load(shared_bundle).models["vehicle"].backend
    assert backend.has_shared_context
    sizes = {"B": 2, "P": 9, "V": 4, "G": 13, "M": 3, "Z": 2}
    x = synthetic_inputs(graph_signatures(CFG)["goal_scorer"], sizes, np.random.default_rng(0), stage=2)
    whole = backend.score_goals(*x.values())
    context = backend.goal_context(x["stage"], x["goals"], x["element_features"], x["polyline_mask"])
    split = backend.score_context(
        x["stage"], x["goals"], x["goal_mask"], context, x["target_context"], x["prefixes"], x["prefix_mask"]
    )
    np.testing.assert_allclose(split, whole, atol=1e-5)


def test_one_target_predicts_the_same_with_and_without_the_cache(shared_bundle, monkeypatch) -> None:
    """With one target the scene row is its own submap, so the cache (tiles, row frame) and the per-call context
    (the call's elements, the target frame) must agree."""
    scene = generate_scene(300001, target_type="vehicle")
    scene = replace(scene, targets=scene.targets[:1])
    monkeypatch.setattr(predictor_module, "SHARE_CONTEXT_FROM_TARGETS", 1)
    with_cache = Predictor.load(shared_bundle).predict(scene)
    monkeypatch.setattr(predictor_module, "shares_context", lambda backend: False)
    per_call = Predictor.load(shared_bundle).predict(scene)
    for a, b in zip(with_cache, per_call):
        np.testing.assert_allclose(a.probabilities, b.probabilities, atol=1e-4)
        np.testing.assert_allclose(a.trajectories, b.trajectories, atol=1e-3)


def test_the_cache_computes_each_cell_once_as_one_call_over_the_whole_row_would(shared_bundle, monkeypatch) -> None:
    """Several targets: every cell's cached context equals one goal_context call over all of the row's elements
    (no tiles, no cut), and the targets' shared cells are computed once."""
    import densetnt_rt.pipeline.pipeline as pipeline_module

    caches = []

    class Counting(pipeline_module.ContextCache):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.asked = [0, 0, 0]
            caches.append(self)

        def lookup(self, backend, stage, cells):
            self.asked[stage] += len(np.unique(cells, axis=0))
            return super().lookup(backend, stage, cells)

    monkeypatch.setattr(pipeline_module, "ContextCache", Counting)
    scene = generate_scene(300001, target_type="vehicle")
    assert len(scene.targets) >= 3
    predictor = Predictor.load(shared_bundle)
    predictor.predict(scene)
    (cache,) = caches
    backend = predictor.models["vehicle"].backend
    stage = 2
    keys, values = cache._keys[stage], cache._values[stage]
    assert 0 < len(keys) == len(np.unique(keys))
    assert sum(len(k) for k in cache._keys) == cache.computed < sum(cache.asked)  # shared cells computed once
    rng = np.random.default_rng(0)
    pick = rng.choice(len(keys), size=min(40, len(keys)), replace=False)
    cells = np.stack([keys[pick] >> 32, (keys[pick] << 32) >> 32], 1)  # back from the keys (sign-extended)
    pts = cache.frame.to_local(cells * cache.spacing_m).astype(np.float32)[None]
    direct = backend.goal_context(np.array([stage]), pts, cache.feats[:, stage], cache.pmask)[0]
    np.testing.assert_allclose(values[pick], direct, atol=2e-5)
