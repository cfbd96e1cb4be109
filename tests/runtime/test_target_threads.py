"""Targets predicted side by side on threads (``Predictor(target_threads=N)``) give exactly the predictions of
one target after another on the same lane backend; a lone target keeps the model's multi-threaded backend."""

from __future__ import annotations

import threading
from dataclasses import replace

import numpy as np
import pytest

from densetnt_rt.errors import ModelError
from densetnt_rt.goals import GoalConfig
from densetnt_rt.pipeline import DecodeConfig
from densetnt_rt.predictor import ModelSpec, Predictor, Task
from densetnt_rt.scene import Scene
from densetnt_rt.vectorise import VectoriserConfig
from tests.runtime.test_pipeline import GaussianBackend
from tests.scenes import straight_road_scene, straight_track


class Rendezvous:
    """Holds each thread's first call until ``parties`` threads have made one (at most 10 s, then the barrier
    breaks and the test fails): the fake backend is so fast that one pool thread could otherwise take every task
    before the other starts, and side by side would go unchecked."""

    def __init__(self, parties: int) -> None:
        self.barrier, self.seen, self.lock = threading.Barrier(parties, timeout=10.0), set(), threading.Lock()

    def arrive(self) -> None:
        name = threading.current_thread().name
        with self.lock:
            first = name not in self.seen
            self.seen.add(name)
        if first:
            self.barrier.wait()


class ThreadRecordingBackend(GaussianBackend):
    """The fake backend, remembering which threads called it."""

    def __init__(self, rendezvous: Rendezvous | None = None):
        super().__init__()
        self.threads: set[str] = set()  # threads that encoded
        self.scored: set[str] = set()  # threads that scored goals
        self.rendezvous = rendezvous

    def encode(self, *args):
        self.threads.add(threading.current_thread().name)
        if self.rendezvous is not None:
            self.rendezvous.arrive()
        return super().encode(*args)

    def score_goals(self, *args):
        self.scored.add(threading.current_thread().name)
        return super().score_goals(*args)


def _spec(agent_type: str, backend, lane, frame: str = "target") -> ModelSpec:
    return ModelSpec(
        agent_type=agent_type,
        backend=backend,
        lane_backend=lane,
        vectoriser=VectoriserConfig(frame=frame),
        goals=GoalConfig(),
        decode=DecodeConfig(goals_per_stage=4, k=5),
        dt_s=0.1,
        future_steps=80,
        info={},
    )


def _scene(n_vehicles: int, pedestrian: bool) -> Scene:
    base = straight_road_scene(length_m=300.0)
    tracks = list(base.tracks)
    for i in range(n_vehicles - 1):  # more cars on the lane, at different speeds
        tracks.append(straight_track(f"v{i}", (20.0 + 15.0 * i, 0.0), (4.0 + 2.0 * i, 0.0)))
    if pedestrian:
        tracks.append(straight_track("p", (60.0, 3.0), (0.0, 1.2), agent_type="pedestrian", length_m=0.5, width_m=0.5))
    targets = ("1", *[f"v{i}" for i in range(n_vehicles - 1)]) + (("p",) if pedestrian else ())
    return replace(base, tracks=tuple(tracks), targets=targets)


def _predictors(frame: str = "target", batched: bool = False, rendezvous: Rendezvous | None = None):
    main = {t: ThreadRecordingBackend() for t in ("vehicle", "pedestrian")}
    lanes = {t: ThreadRecordingBackend(rendezvous) for t in ("vehicle", "pedestrian")}
    models = {t: _spec(t, main[t], lanes[t], frame) for t in main}
    one_by_one = {t: _spec(t, ThreadRecordingBackend(), None, frame) for t in main}
    side = Predictor(models, target_threads=2, batched=batched)
    return side, Predictor(one_by_one, batched=batched), main, lanes


@pytest.mark.parametrize("n_vehicles, pedestrian", [(4, True), (3, False), (1, True)])
def test_side_by_side_equals_one_after_another(n_vehicles, pedestrian):
    scene = _scene(n_vehicles, pedestrian)
    side, alone, main, lanes = _predictors(rendezvous=Rendezvous(2))  # every case has 2 targets or more
    got, want = side.predict(scene), alone.predict(scene)
    assert [p.track_id for p in got] == list(scene.targets)
    for a, b in zip(got, want):
        assert a.track_id == b.track_id and a.model == b.model
        np.testing.assert_array_equal(a.trajectories, b.trajectories)
        np.testing.assert_array_equal(a.probabilities, b.probabilities)
        np.testing.assert_array_equal(a.heatmap, b.heatmap)
        np.testing.assert_array_equal(a.candidates, b.candidates)
    n = n_vehicles + pedestrian
    used = set().union(*(b.threads for b in lanes.values()))
    assert all(name.startswith("densetnt-target") for name in used) and len(used) == min(2, n) * (n > 1)
    assert not any(b.threads for b in main.values())  # several targets: only the lane backends


@pytest.mark.parametrize("frame, batched", [("polyline", False), ("target", True), ("polyline", True)])
def test_shared_encoding_and_padded_calls_side_by_side_equal_one_after_another(frame, batched):
    """A scene model encodes the targets once, then decodes them side by side; batched: one task per model."""
    scene = _scene(4, True)
    side, alone, main, lanes = _predictors(frame, batched)
    for a, b in zip(side.predict(scene), alone.predict(scene)):
        assert a.track_id == b.track_id
        np.testing.assert_array_equal(a.trajectories, b.trajectories)
        np.testing.assert_array_equal(a.probabilities, b.probabilities)
        np.testing.assert_array_equal(a.heatmap, b.heatmap)
    assert main["vehicle"].threads == {threading.current_thread().name}  # the encoder: once, before the tasks
    assert not any(b.scored for b in main.values())  # the decoding: side by side, on the lane backends
    scored = set().union(*(b.scored for b in lanes.values()))
    assert scored and all(name.startswith("densetnt-target") for name in scored)


def test_a_lone_target_runs_on_the_models_own_backend():
    side, _, main, lanes = _predictors()
    side.predict(_scene(1, False))
    assert main["vehicle"].threads == {threading.current_thread().name}
    assert not any(b.threads for b in lanes.values())


def test_target_threads_must_be_positive():
    with pytest.raises(ModelError, match="target_threads"):
        Predictor({"vehicle": _spec("vehicle", GaussianBackend(), None)}, target_threads=0)


def test_side_by_side_the_costliest_tasks_start_first_and_results_keep_the_task_order():
    """The two threads first take the two costliest tasks (the fastest targets), so that no thread is left with
    a long task at the end while the other has nothing to do; the results still come back in task order."""
    side = Predictor({"vehicle": _spec("vehicle", GaussianBackend(), GaussianBackend())}, target_threads=2)
    rendezvous, started, lock = Rendezvous(2), [], threading.Lock()

    def task(name: str):
        def run(lanes: bool):
            assert lanes
            with lock:
                started.append(name)
            rendezvous.arrive()
            return [name]

        return run

    costs = {"parked": 0.0, "fast": 13.6, "slow": 1.2, "mid": 9.6, "still": 0.1}
    out = side._run([Task(task(name), cost) for name, cost in costs.items()])
    assert out == [[name] for name in costs]
    assert set(started[:2]) == {"fast", "mid"} and len(started) == len(costs)
