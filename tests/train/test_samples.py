"""Scenes -> samples: future in the target frame, horizon goals with gaps, target filtering, the npz cache."""

from __future__ import annotations

import os
import re

import numpy as np
import pytest

from densetnt.train import cache as cache_mod
from densetnt.train.cache import cache_path, find_scene_files, load_cached
from densetnt.train.config import TrainConfig
from densetnt.train.data import SceneFileDataset, collate
from densetnt.train.samples import horizon_goals, sample_at, scene_samples, target_future, training_targets
from densetnt_rt.scene import save_scene
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene, target_frame
from tests.scenes import straight_road_scene
from tests.train.scenes import write_scenes

CFG = TrainConfig.from_dict({"model": {"hidden_size": 16}})


def test_future_is_in_the_target_frame():
    scene = straight_road_scene(heading_rad=0.7, offset=(100.0, -40.0))  # target at 10 m/s along the lane
    frame = target_frame(prepare_scene(scene, VectoriserConfig()), "1")
    future, valid = target_future(scene, "1", frame, 80)
    assert valid.all()
    np.testing.assert_allclose(future[:, 0], 0.0, atol=1e-4)
    np.testing.assert_allclose(future[:, 1], np.arange(1, 81) * 1.0, atol=1e-4)  # 1 m per 0.1 s step ahead
    short, short_valid = target_future(scene, "1", frame, 100)  # 80 future steps in the scene
    assert short_valid[:80].all() and not short_valid[80:].any() and np.all(short[80:] == 0)


def test_horizon_goals_fill_gaps_from_the_nearest_valid_step():
    future = np.stack([np.arange(80.0), np.zeros(80)], 1).astype(np.float32)
    valid = np.ones(80, bool)
    valid[27:32] = False  # 3 s step (29) missing: 26 and 32 are both 3 steps away, the earlier wins
    valid[79] = False
    goals, ok = horizon_goals(future, valid, (29, 49, 79))
    assert ok.tolist() == [False, True, False]
    assert goals[:, 0].tolist() == [26.0, 49.0, 78.0]
    none, none_ok = horizon_goals(future, np.zeros(80, bool), (29, 49, 79))
    assert not none_ok.any() and np.all(none == 0)


def test_training_targets_filter_type_and_future():
    scene = straight_road_scene()
    assert training_targets(scene, "vehicle") == ["1"]
    assert training_targets(scene, "pedestrian") == []
    assert training_targets(scene.observed(), "vehicle") == []  # no future step at all


def test_scene_samples_layout():
    arrays = scene_samples(straight_road_scene(), CFG.data, CFG.model)
    s = sample_at(arrays, 0, CFG.model)
    assert s.vectors.shape[1:] == (10, 30) and s.vector_mask.shape == s.vectors.shape[:2]
    assert s.vectors[0, 0, 15] == 1.0  # polyline 0 is the target (is_target feature)
    assert s.goals.ndim == 2 and len(s.goals) > 100
    np.testing.assert_allclose(s.true_goals, [[0, 30], [0, 50], [0, 80]], atol=1e-3)
    batch = collate([s, s])
    assert batch.vectors.shape[0] == 2 and batch.polyline_mask.all()


def test_cache_is_written_reused_and_rebuilt_when_the_source_changes(tmp_path, monkeypatch):
    (path,) = write_scenes(tmp_path / "scenes", [3])
    first = load_cached(path, CFG.data, CFG.model, tmp_path / "cache")
    npz = cache_path(tmp_path / "cache", CFG.data.cache_key(CFG.model), path)
    assert npz.exists()
    calls = []
    real = cache_mod.scene_samples
    monkeypatch.setattr(cache_mod, "scene_samples", lambda *a: calls.append(1) or real(*a))
    again = load_cached(path, CFG.data, CFG.model, tmp_path / "cache")
    assert calls == [] and all(np.array_equal(first[k], again[k]) for k in first)
    save_scene(straight_road_scene(), path)
    os.utime(path, ns=(1, 1))  # a different stamp even within the same mtime tick
    rebuilt = load_cached(path, CFG.data, CFG.model, tmp_path / "cache")
    assert calls == [1] and str(rebuilt["scene_id"]) == "straight"


def test_cache_key_follows_the_goal_and_vectoriser_settings():
    sparse = TrainConfig.from_dict({"data": {"goals": {"mode": "sparse"}}})
    ped = TrainConfig.from_dict({"data": {"agent_type": "pedestrian"}})
    keys = {c.data.cache_key(c.model) for c in (CFG, sparse, ped)}
    assert len(keys) == 3


def test_scene_file_dataset_indexes_every_target(tmp_path):
    files = write_scenes(tmp_path / "s", [0, 1, 2])
    assert find_scene_files(tmp_path / "s") == files
    ds = SceneFileDataset(files, CFG.data, CFG.model, tmp_path / "cache")
    mem = SceneFileDataset(files, CFG.data, CFG.model, None)
    assert len(ds) == len(mem) == 3
    np.testing.assert_array_equal(ds[2].goals, mem[2].goals)
    with pytest.raises(FileNotFoundError, match=re.escape("missing: no such file or directory")):
        find_scene_files(tmp_path / "missing")
