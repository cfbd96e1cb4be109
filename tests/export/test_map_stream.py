"""A ``map_context: map`` bundle in a stream of frames: the first frame keeps every segment of its region encoded
and every goal cell's context it computed, the next frames encode only their agents and compute only cells new to
them; a changed signal or another map starts over. The stream's map encodings see the whole prepared region, a
cold frame's only the scene row, so the first frame predicts close to a cold one, not equal (with random weights,
whose flat heatmaps flip picks on any change, later frames may pick other modes: docs/decisions.md)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import densetnt_rt.pipeline.encode as encode_module
from densetnt.synth import generate_scene
from densetnt_rt import Predictor, StreamingPredictor
from densetnt_rt.errors import ModelError
from densetnt_rt.model.manifest import STREAM_GRAPHS
from densetnt_rt.pipeline.map_stream import MapStore
from densetnt_rt.scene.model import MapData, SignalState
from tests.runtime.test_streaming_predictor import _frames


@pytest.fixture(scope="module")
def bundle(map_context_bundle):
    return map_context_bundle


def _computed(monkeypatch) -> list[list[int]]:
    """Per ContextCache made, the cells it computed per stage (filled as it computes)."""
    made: list[list[int]] = []

    class Counting(encode_module.ContextCache):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self.computed)

    monkeypatch.setattr(encode_module, "ContextCache", Counting)
    return made


def test_a_stream_encodes_the_map_once_and_predicts_as_cold_frames(bundle, monkeypatch):
    assert set(STREAM_GRAPHS) <= set(Predictor.load(bundle).models["vehicle"].backend.sessions)
    scene = generate_scene(300001, target_type="vehicle")
    frames = _frames(scene, 3)
    assert len(frames[0].targets) >= 3
    cold, stream = Predictor.load(bundle), StreamingPredictor(Predictor.load(bundle))
    made = _computed(monkeypatch)
    for i, frame in enumerate(frames):
        streamed, alone = stream.predict(frame), cold.predict(frame)
        assert [p.track_id for p in streamed] == [p.track_id for p in alone]
        assert all(np.isfinite(p.trajectories).all() and abs(p.probabilities.sum() - 1) < 1e-5 for p in streamed)
        if i == 0:  # the same row, its map segments encoded with the region's around them: centimetres apart
            for a, b in zip(streamed, alone, strict=True):
                np.testing.assert_allclose(a.trajectories, b.trajectories, atol=0.05)
                np.testing.assert_allclose(a.probabilities, b.probabilities, atol=1e-3)
    store = stream.stores["vehicle"]
    assert store.map_calls == 1  # targets move a few metres: the first frame's region holds their segments
    first, second = sum(made[0]), sum(made[2])  # the stream's caches are made[0], [2], [4]; cold ones between
    assert 0 < second < first / 4  # the next frame computes only the cells new to it (and the targets' own)
    assert all(len(keys) > 0 for keys, _ in store.contexts)


def test_a_changed_signal_or_another_map_starts_the_store_over(bundle):
    scene = generate_scene(300001, target_type="vehicle")
    frames = _frames(scene, 2)
    stream = StreamingPredictor(Predictor.load(bundle))
    stream.predict(frames[0])
    store = stream.stores["vehicle"]
    kept = len(store.ids)
    assert kept > 0 and store.map_calls == 1
    red = tuple(SignalState(lane.id, "stop") for lane in frames[1].map.lanes)  # every lane's signal changes
    assert red != frames[1].signals
    stream.predict(replace(frames[1], signals=red))
    assert stream.stores["vehicle"] is store and store.map_calls == 2  # encoded again from the start
    stream.predict(replace(frames[1], map=replace(frames[1].map)))
    assert stream.stores["vehicle"] is not store  # another map object: a new store


def test_a_frame_without_a_map_streams_as_a_cold_frame(bundle):
    scene = generate_scene(300001, target_type="vehicle")
    bare = replace(scene, map=MapData())
    stream, cold = StreamingPredictor(Predictor.load(bundle)), Predictor.load(bundle)
    for a, b in zip(stream.predict(bare), cold.predict(bare), strict=True):
        np.testing.assert_allclose(a.trajectories, b.trajectories, atol=1e-5)
    assert stream.stores["vehicle"].map_calls == 0


def test_what_no_recent_frame_used_is_dropped(bundle, monkeypatch):
    scene = generate_scene(300001, target_type="vehicle")
    frames = _frames(scene, 3)
    lone = replace(frames[1], targets=frames[1].targets[:1])  # one target: a smaller row than the scene's
    stream = StreamingPredictor(Predictor.load(bundle), keep_frames=1)
    made = _computed(monkeypatch)
    stream.predict(frames[0])
    store = stream.stores["vehicle"]
    everything, cells = len(store.ids), [len(k) for k, _ in store.contexts]
    stream.predict(lone)  # the other targets' segments and cells go unused and are dropped
    assert 0 < len(store.ids) < everything and (store.used == store.frame - 1).all()
    left = [len(k) for k, _ in store.contexts]  # the cells among the lone target's candidates stay
    assert all(0 < m <= n for m, n in zip(left, cells, strict=True)) and sum(left) < sum(cells)
    assert all((u == store.frame - 1).all() for u in store.context_used)
    assert sum(made[1]) < sum(made[0]) / 4  # its own cells were kept from the first frame
    for p in stream.predict(frames[2]):  # the scene again: what was dropped is computed again
        assert np.isfinite(p.trajectories).all() and abs(p.probabilities.sum() - 1) < 1e-5
    assert store.map_calls == 2 and sum(made[2]) > sum(made[1])


def test_a_store_keeps_for_keep_frames_then_drops():
    store = MapStore()
    store._add(
        np.array([3, 5]), np.zeros((2, 1), np.float32), np.ones((2, 4), np.float32), np.ones((2, 3, 4), np.float32)
    )
    store.commit(keep_frames=2)  # frame 0 used both
    store.used[np.searchsorted(store.ids, 5)] = store.frame  # frame 1 uses segment 5 only
    store.commit(keep_frames=2)
    assert list(store.ids) == [3, 5]  # 3 was used one frame ago: within 2 frames
    store.commit(keep_frames=2)  # frame 2 uses nothing
    assert list(store.ids) == [5] and store.x.shape == (1, 4) and store.el.shape == (1, 3, 4)
    store.commit(keep_frames=2)
    assert len(store.ids) == 0


def test_keep_frames_must_be_positive(bundle):
    with pytest.raises(ModelError, match="keep_frames"):
        StreamingPredictor(Predictor.load(bundle), keep_frames=0)
