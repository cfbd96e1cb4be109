"""StreamingPredictor: successive frames of one map reuse its resampled geometry and predict exactly what the
plain predictor predicts frame by frame; a new map object starts over."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from densetnt_rt import Predictor, StreamingPredictor, load_scene
from densetnt_rt.evaluation import StreamReplay
from densetnt_rt.goals import GoalConfig, sample_goals
from densetnt_rt.scene.frames import frames_at
from densetnt_rt.scene.model import VALID
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene, vectorise_targets
from densetnt_rt.vectorise.prepared import map_geometry

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "runtime" / "densetnt_rt" / "examples").glob("*.json.gz"))


def _frames(scene, n: int):
    """The scene at n successive current steps from its own (the same map object)."""
    return frames_at(scene, range(scene.current_index, scene.current_index + n))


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


def test_frames_share_the_map_and_keep_the_targets_valid_at_their_step():
    scene = load_scene(EXAMPLES[0])
    c = scene.current_index
    hidden = scene.targets[-1]
    states = scene.track(hidden).states.copy()
    states[c - 1, VALID] = 0.0  # one target not seen one step before now
    tracks = tuple(replace(t, states=states) if t.id == hidden else t for t in scene.tracks)
    scene = replace(scene, tracks=tracks)
    each, same = frames_at(scene, [c - 2, c - 1, c]), frames_at(scene, [c - 2, c - 1, c], same_targets=True)
    assert [f.current_index for f in each] == [c - 2, c - 1, c] and all(f.map is scene.map for f in each)
    assert each[0].targets == each[2].targets == scene.targets and hidden not in each[1].targets
    assert all(f.targets == tuple(t for t in scene.targets if t != hidden) for f in same)
    with pytest.raises(ValueError, match="outside"):
        frames_at(scene, [scene.num_steps])


def test_a_stream_replay_of_a_pack_without_map_stream_equals_the_cold_prediction(monkeypatch):
    scene = load_scene(EXAMPLES[1])
    predictor = Predictor.load()
    cold = predictor.predict(scene)
    steps: list[int] = []
    plain = Predictor.predict

    def recording(self, frame, *args, **kwargs):
        steps.append(frame.current_index)
        return plain(self, frame, *args, **kwargs)

    monkeypatch.setattr(Predictor, "predict", recording)
    replayed = StreamReplay(predictor, 3).predict(scene)
    c = scene.current_index
    assert steps == [c - 3, c - 2, c - 1, c]  # the earlier steps streamed first, then the scene's own
    for a, b in zip(replayed, cold, strict=True):
        assert a.track_id == b.track_id
        np.testing.assert_allclose(a.trajectories, b.trajectories, atol=1e-5)
        np.testing.assert_allclose(a.probabilities, b.probabilities, atol=1e-7)
    assert StreamReplay(predictor, 3).route("vehicle") is predictor.route("vehicle")
    with pytest.raises(ValueError, match="frames_before"):
        StreamReplay(predictor, 0)
