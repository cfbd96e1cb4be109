"""A shared-goal-context bundle end to end: six graphs, the split calls equal the whole scorer, and the runtime's
scene cache (each cell's context computed once for all targets, in tiles) predicts what scoring every target's
call on its own does, while computing far fewer cells than the targets hold."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import densetnt_rt.predictor as predictor_module
from densetnt.synth import generate_scene
from densetnt_export.inputs import synthetic_inputs
from densetnt_export.signature import graph_signatures
from densetnt_rt.goals import sample_goals
from densetnt_rt.model.manifest import SHARED_GRAPHS
from densetnt_rt.pipeline.shared_context import DONE, cell_keys
from densetnt_rt.predictor import Predictor
from densetnt_rt.vectorise import prepare_scene
from densetnt_rt.vectorise.vectoriser import target_frame
from tests.export.conftest import SCENE_CFG, export_scene_bundle

CFG = SCENE_CFG


@pytest.fixture(scope="module")
def shared_bundle(tmp_path_factory):
    return export_scene_bundle(CFG, tmp_path_factory.mktemp("shared"))


@pytest.fixture(scope="module")
def options_bundle(tmp_path_factory):
    """The scorer's options in one bundle: the log bump width and the goal-target hidden layer."""
    return export_scene_bundle(replace(CFG, goal_bump="log", goal_target="mlp"), tmp_path_factory.mktemp("options"))


@pytest.fixture(scope="module")
def route_bundle(tmp_path_factory):
    return export_scene_bundle(replace(CFG, goal_route="element"), tmp_path_factory.mktemp("route"))


@pytest.fixture(scope="module")
def lane_bundle(tmp_path_factory):
    return export_scene_bundle(replace(CFG, goal_route="lane"), tmp_path_factory.mktemp("lane"))


@pytest.mark.parametrize("bundle", ["shared_bundle", "options_bundle", "route_bundle", "lane_bundle"])
def test_six_graphs_and_the_split_calls_equal_the_whole_scorer(bundle, request) -> None:
    name, bundle = bundle, request.getfixturevalue(bundle)
    doc = json.loads((bundle / "model.json").read_text())
    assert set(doc["graphs"]) == {"encoder", "goal_scorer", "completer", *SHARED_GRAPHS}
    backend = Predictor.load(bundle).models["vehicle"].backend
    assert backend.has_shared_context
    sizes = {"B": 2, "P": 9, "V": 4, "G": 13, "M": 3, "Z": 2}
    cfg = replace(CFG, goal_route="lane") if name == "lane_bundle" else CFG
    x = synthetic_inputs(graph_signatures(cfg)["goal_scorer"], sizes, np.random.default_rng(0), stage=2)
    whole = backend.score_goals(*x.values())
    keys = backend.context_keys(x["stage"], x["element_features"])
    context = backend.goal_context(x["stage"], x["goals"], keys, x["polyline_mask"])
    args = (x["stage"], x["goals"], x["goal_mask"], context, x["target_context"], x["prefixes"], x["prefix_mask"])
    assert backend.context_reads_elements == (name in ("route_bundle", "lane_bundle"))
    assert backend.reads_routes == (name == "lane_bundle")
    elements = (x["element_features"], x["polyline_mask"]) if backend.context_reads_elements else ()
    elements += (x["element_routes"],) if backend.reads_routes else ()
    np.testing.assert_allclose(backend.score_context(*args, *elements), whole, atol=1e-5)


def _counting_cache(monkeypatch, caches: list):
    """ContextCache instances that record the rows each stage was asked for."""
    import densetnt_rt.pipeline.encode as encode_module

    class Keys:  # the caller's backend, counting the element-key calls
        def __init__(self, inner, calls: list[int]) -> None:
            self.inner, self.calls = inner, calls

        def context_keys(self, stage, element_features):
            self.calls[int(stage[0])] += 1
            return self.inner.context_keys(stage, element_features)

        def goal_context(self, *args):
            return self.inner.goal_context(*args)

    class Counting(encode_module.ContextCache):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.asked: list[list[np.ndarray]] = [[], [], []]
            self.key_calls = [0, 0, 0]
            caches.append(self)

        def lookup(self, backend, stage, slots):
            self.asked[stage].append(np.unique(slots))
            return super().lookup(Keys(backend, self.key_calls), stage, slots)

    monkeypatch.setattr(encode_module, "ContextCache", Counting)


@pytest.mark.parametrize("bundle", ["shared_bundle", "map_context_bundle", "route_bundle", "lane_bundle"])
def test_one_target_predicts_the_same_with_and_without_the_cache(bundle, monkeypatch, request) -> None:
    """With one target the scene row is its own submap, so the cache (tiles, row frame) and the per-call context
    (the call's elements, the target frame) must agree; a map_context=map model's cache and calls both read the
    map elements only."""
    shared_bundle = request.getfixturevalue(bundle)
    scene = generate_scene(300001, target_type="vehicle")
    scene = replace(scene, targets=scene.targets[:1])
    caches: list = []
    _counting_cache(monkeypatch, caches)
    monkeypatch.setattr(predictor_module, "SHARE_CONTEXT_FROM_TARGETS", 1)
    with_cache = Predictor.load(shared_bundle).predict(scene)
    assert len(caches) == 1 and all(caches[0].asked)  # the cache served every stage
    agents = caches[0].pmask.sum() < caches[0].feats.shape[2]  # agent elements out of a map-context cache
    assert agents == (bundle == "map_context_bundle")
    monkeypatch.setattr(predictor_module, "shares_context", lambda backend: False)
    per_call = Predictor.load(shared_bundle).predict(scene)
    assert len(caches) == 1
    for a, b in zip(with_cache, per_call):
        np.testing.assert_allclose(a.probabilities, b.probabilities, atol=1e-4)
        np.testing.assert_allclose(a.trajectories, b.trajectories, atol=1e-3)


def test_the_cache_computes_each_cell_once_as_one_call_over_the_whole_row_would(shared_bundle, monkeypatch) -> None:
    """Several targets sharing cells: every cell asked at a stage is computed exactly once, and its cached context
    equals one goal_context call over all of the row's elements (no tiles, no cut)."""
    caches: list = []
    _counting_cache(monkeypatch, caches)
    scene = generate_scene(300001, target_type="vehicle")
    predictor = Predictor.load(shared_bundle)
    predictor.predict(scene)
    spec = predictor.models["vehicle"]
    gb = sample_goals(prepare_scene(scene, spec.vectoriser, list(scene.targets), None), list(scene.targets), spec.goals)
    assert gb.cells is not None
    per_target = [gb.cells[b, gb.mask[b]] for b in range(len(scene.targets))]
    (cache,) = caches
    assert len(per_target) == len(scene.targets) >= 3
    distinct = len(np.unique(np.concatenate([cell_keys(c) for c in per_target])))
    assert distinct < sum(len(c) for c in per_target)  # the targets' candidates overlap on the scene lattice
    for stage in range(3):
        asked = np.unique(np.concatenate(cache.asked[stage]))
        assert (
            cache.computed[stage] == len(asked) == (cache._state[stage] == DONE).sum()
        )  # each cell once, whoever asked
        np.testing.assert_array_equal(np.flatnonzero(cache._state[stage] == DONE), asked)
    assert cache.key_calls == [1, 1, 1]  # each element's keys once per stage, however many tiles it reaches
    backend = predictor.models["vehicle"].backend
    stage = 2
    lattice = len(cache.keys)  # the rows after these: the targets' own positions
    done = np.flatnonzero(cache._state[stage][:lattice] == DONE)
    pick = np.random.default_rng(0).choice(done, size=min(40, len(done)), replace=False)
    cells, values = cache.cells[pick], cache._values[stage][pick]
    np.testing.assert_array_equal(cell_keys(cells), cache.keys[pick])  # the cells back from the keys
    pts = cache.frame.to_local(cells * cache.spacing_m).astype(np.float32)[None]
    keys = backend.context_keys(np.array([stage]), cache.feats[:, stage])
    direct = backend.goal_context(np.array([stage]), pts, keys, cache.pmask)[0]
    np.testing.assert_allclose(values, direct, atol=2e-5)
    prepared = prepare_scene(scene, spec.vectoriser, list(scene.targets), None)
    own = np.stack([target_frame(prepared, t).origin for t in scene.targets])
    extra = np.arange(lattice, lattice + len(own))  # each target's own position, off the lattice, in order
    assert (cache._state[0][extra] == DONE).all()  # in every target's 3 s reach: asked and cached
    pts = cache.frame.to_local(own).astype(np.float32)[None]
    keys = backend.context_keys(np.array([0]), cache.feats[:, 0])
    direct = backend.goal_context(np.array([0]), pts, keys, cache.pmask)[0]
    np.testing.assert_allclose(cache._values[0][extra], direct, atol=2e-5)


@pytest.mark.parametrize("bundle", ["shared_bundle", "route_bundle", "lane_bundle"])
def test_targets_batched_through_the_cache_predict_as_target_by_target(bundle, monkeypatch, request) -> None:
    """``batched``: a scene's targets go through each stage's scorer call together, their contexts read from the
    one cache in one lookup (padded candidates get none); the same predictions as one target after another."""
    caches: list = []
    _counting_cache(monkeypatch, caches)
    scene = generate_scene(300001, target_type="vehicle")
    one_by_one = Predictor.load(request.getfixturevalue(bundle))
    alone = one_by_one.predict(scene)
    together = Predictor(one_by_one.models, batched=True).predict(scene)
    assert len(caches) == 2 and all(caches[1].asked)  # the batched prediction read its contexts from its cache
    assert len(together) == len(alone) >= 3
    for a, b in zip(alone, together):
        assert a.track_id == b.track_id
        np.testing.assert_allclose(b.probabilities, a.probabilities, atol=1e-5)
        np.testing.assert_allclose(b.trajectories, a.trajectories, atol=1e-4)


def test_candidates_off_the_lattice_keep_their_own_calls() -> None:
    """Sparse anchors are no lattice cells: the goal batch carries none, so no target shares contexts."""
    scene = generate_scene(300001, target_type="vehicle")
    predictor = Predictor.load()
    spec = predictor.models["vehicle"]
    ids = list(scene.targets)
    prepared = prepare_scene(scene, spec.vectoriser, ids, None)
    assert sample_goals(prepared, ids, replace(spec.goals, mode="sparse")).cells is None


def test_a_bundle_with_part_of_the_shared_graphs_is_refused(shared_bundle, tmp_path) -> None:
    import shutil

    from densetnt_rt.errors import ModelError
    from densetnt_rt.model.manifest import read_manifest

    folder = tmp_path / "b"
    shutil.copytree(shared_bundle, folder)
    doc = json.loads((folder / "model.json").read_text())
    del doc["graphs"]["context_keys"]
    (folder / "model.json").write_text(json.dumps(doc))
    with pytest.raises(ModelError, match="graphs: goal_context without context_keys"):
        read_manifest(folder / "model.json")
