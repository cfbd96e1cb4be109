"""Recorded tracks' missing numbers reach the predictor as NaN on steps flagged valid (an in-memory scene from a
live tracker is not validated like a scene file): the vectoriser repairs them (densetnt_rt.vectorise.history)
instead of failing deep inside numpy."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from densetnt_rt.scene.model import HEADING, VALID, VX, VY, X
from densetnt_rt.vectorise.history import repair_histories


def _hist(steps: int = 5, dt_s: float = 0.1) -> np.ndarray:
    """(1, steps, 6): an agent at 10 m/s along +x, every step valid."""
    h = np.zeros((1, steps, 6))
    h[0, :, X] = 10.0 * dt_s * np.arange(steps)
    h[0, :, VX] = 10.0
    h[0, :, VALID] = 1.0
    return h


def test_finite_histories_come_back_untouched():
    h = _hist()
    before = h.copy()
    assert repair_histories(h, 0.1) is h
    np.testing.assert_array_equal(h, before)


def test_a_missing_velocity_is_the_displacement_to_the_nearest_valid_step():
    h = _hist(6)
    h[0, 1, VALID] = 0.0  # step 1 not observed: step 2's nearest earlier valid step is 0, two steps back
    h[0, [0, 2, 5], VX] = np.nan
    h[0, 5, VY] = np.nan
    out = repair_histories(h, 0.1)
    np.testing.assert_allclose(out[0, 2, [VX, VY]], [10.0, 0.0])  # (2 m - 0 m) / 0.2 s
    np.testing.assert_allclose(out[0, 5, [VX, VY]], [10.0, 0.0])  # from step 4
    np.testing.assert_allclose(out[0, 0, [VX, VY]], [10.0, 0.0])  # nothing earlier: from step 2, the next
    assert (out[0, :, VALID] == [1, 0, 1, 1, 1, 1]).all()


def test_a_lone_valid_step_without_velocity_stands_still():
    h = _hist(3)
    h[0, :2, VALID] = 0.0
    h[0, 2, VX] = np.nan
    np.testing.assert_array_equal(repair_histories(h, 0.1)[0, 2, [VX, VY]], [0.0, 0.0])


def test_a_step_without_position_or_heading_counts_as_not_observed():
    h = _hist(4)
    h[0, 1, X] = np.nan
    h[0, 2, HEADING] = np.inf
    h[0, 3, VY] = np.nan  # repaired from step 0, the nearest earlier step still observed
    out = repair_histories(h, 0.1)
    assert (out[0, :, VALID] == [1, 0, 0, 1]).all()
    assert np.isfinite(out).all()
    np.testing.assert_allclose(out[0, 3, [VX, VY]], [10.0, 0.0])


def test_non_finite_numbers_on_unobserved_steps_become_zero():
    h = _hist(3)
    h[0, 0, VALID] = 0.0
    h[0, 0, :VALID] = np.nan
    out = repair_histories(h, 0.1)
    np.testing.assert_array_equal(out[0, 0], np.zeros(6))
    np.testing.assert_array_equal(out[0, 1:], _hist(3)[0, 1:])


def _with_states(scene, fn):
    return replace(scene, tracks=tuple(replace(t, states=fn(t.states.copy())) for t in scene.tracks))


def _same(a, b):
    assert [p.track_id for p in a] == [p.track_id for p in b]
    for p, q in zip(a, b):
        np.testing.assert_array_equal(p.trajectories, q.trajectories)
        np.testing.assert_array_equal(p.probabilities, q.probabilities)


def test_the_pack_predicts_a_scene_whose_velocities_are_missing_as_from_its_positions(example, predictor):
    c, dt = example.current_index, example.dt_s

    def nan_velocity(s):
        s[: c + 1, VX : VY + 1] = np.nan
        return s

    def position_velocity(s):
        # what the repair computes for a track observed at every step of the window: backward differences,
        # the window's first step from its next one
        lo = c - 10
        v = np.diff(s[lo : c + 1, :2], axis=0) / dt
        s[lo + 1 : c + 1, VX : VY + 1] = v
        s[lo, VX : VY + 1] = v[0]
        return s

    full = [t.id for t in example.tracks if t.valid[c - 10 : c + 1].all()]
    scene = replace(example, tracks=tuple(t for t in example.tracks if t.id in full))
    scene = replace(scene, targets=tuple(t for t in scene.targets if t in full))
    assert scene.targets
    repaired = predictor.predict(_with_states(scene, nan_velocity))
    _same(repaired, predictor.predict(_with_states(scene, position_velocity)))


def test_the_pack_reads_a_valid_step_without_position_as_unobserved(example, predictor):
    c = example.current_index
    first = example.track(example.targets[0]).states[c, :2]
    others = [t for t in example.tracks if t.id not in example.targets and t.valid[c - 3] and t.valid[c]]
    agent = min(others, key=lambda t: np.hypot(*(t.states[c, :2] - first))).id  # inside the first target's submap

    def edit(lost):
        def fn_for(track):
            s = track.states.copy()
            if track.id == agent:
                if lost:
                    s[c - 3, :2] = np.nan
                else:
                    s[c - 3, VALID] = 0.0
            return s

        return replace(example, tracks=tuple(replace(t, states=fn_for(t)) for t in example.tracks))

    _same(predictor.predict(edit(lost=True)), predictor.predict(edit(lost=False)))
