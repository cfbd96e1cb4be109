"""StreamingPredictor: successive frames of one map reuse its resampled geometry and predict exactly what the
plain predictor predicts frame by frame; a new map object starts over."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from densetnt_rt import Predictor, StreamingPredictor, load_scene
from densetnt_rt.goals import GoalConfig, sample_goals
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene, vectorise_targets
from densetnt_rt.vectorise.prepared import map_geometry

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "runtime" / "densetnt_rt" / "examples").glob("*.json.gz"))


def _frames(scene, n: int):
    """The scene at n successive current steps (the same map object), keeping targets valid at each."""
    out = []
    for i in range(n):
        c = scene.current_index + i
        targets = tuple(t for t in scene.targets if scene.track(t).states[c, 5] > 0.5)
        out.append(replace(scene, current_index=c, targets=targets))
    return out


@pytest.mark.parametrize("path", EXAMPLES[:2])
def test_frames_of_one_map_predict_as_each_frame_alone(path):
    predictor = Predictor.load()
    stream = StreamingPredictor(predictor)
    frames = _frames(load_scene(path), 3)
    for frame in frames:
        for a, b in zip(stream.predict(frame), predictor.predict(frame), strict=True):
            assert a.track_id == b.track_id
            np.testing.assert_allclose(a.trajectories, b.trajectories, atol=1e-5)
            np.testing.assert_allclose(a.probabilities, b.probabilities, atol=1e-7)
            np.testing.assert_allclose(a.candidates, b.candidates, atol=1e-9)
    maps = stream._maps
    assert len(maps) == len({spec.vectoriser for spec in predictor.models.values()})  # one geometry per config
    stream.predict(frames[0])
    assert stream._maps is maps  # the same map object: reused
    other = replace(frames[0], map=replace(frames[0].map))
    stream.predict(other)
    assert stream._maps is not maps  # another map object: started over


@pytest.mark.parametrize("frame", ["target", "polyline"])
def test_the_map_geometry_gives_every_target_the_same_polylines_and_candidates(frame):
    """The whole map's geometry and the region-cut resampling differ only far outside every submap (beyond the
    20 m region margin), so what each target is given is the same."""
    scene = load_scene(EXAMPLES[1])
    cfg = VectoriserConfig(submap_horizon_s=8.0, frame=frame)
    cold = prepare_scene(scene, cfg)
    warm = prepare_scene(scene, cfg, geometry=map_geometry(scene, cfg))
    a, b = vectorise_targets(cold, cold.target_ids), vectorise_targets(warm, warm.target_ids)
    np.testing.assert_allclose(a.vectors, b.vectors, atol=1e-6)  # the two resamplings round differently (1e-11)
    np.testing.assert_array_equal(a.vector_mask, b.vector_mask)
    np.testing.assert_allclose(a.poses, b.poses, atol=1e-6)
    ga, gb = sample_goals(cold, cold.target_ids, GoalConfig()), sample_goals(warm, warm.target_ids, GoalConfig())
    np.testing.assert_array_equal(ga.points, gb.points)
