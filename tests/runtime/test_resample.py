"""A scene at another rate (a 5 or 20 Hz tracker) is predicted by resampling its observed past to the model's step
(densetnt_rt.scene.resample): states at the model's steps interpolated between adjacent valid source steps, never
across a gap or beyond the first valid one."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from densetnt_rt.errors import InputError
from densetnt_rt.evaluation import evaluate_predictor
from densetnt_rt.scene.model import HEADING, VALID, Scene, Track
from densetnt_rt.scene.resample import resample_observed


def _scene(dt_s: float, steps: int, heading=None) -> Scene:
    """One track driving +x at 10 m/s, observed for ``steps`` steps of ``dt_s``, the last one now."""
    t = (np.arange(steps) - (steps - 1)) * dt_s
    s = np.zeros((steps, 6))
    s[:, 0], s[:, 3], s[:, VALID] = 10.0 * t, 10.0, 1.0
    if heading is not None:
        s[:, HEADING] = heading(t)
    track = Track(id="a", type="vehicle", length_m=4.5, width_m=1.9, states=s)
    return Scene(scenario_id="r", dt_s=dt_s, current_index=steps - 1, tracks=(track,), targets=("a",))


def test_20_hz_to_10_hz_keeps_every_second_step_exactly():
    fine = _scene(0.05, 21)
    out = resample_observed(fine, 0.1)
    assert out.dt_s == 0.1 and out.current_index == 10
    np.testing.assert_array_equal(out.tracks[0].states, fine.tracks[0].states[::2])


def test_5_hz_to_10_hz_interpolates_between_steps():
    out = resample_observed(_scene(0.2, 6), 0.1)
    assert out.current_index == 10
    want = _scene(0.1, 11).tracks[0].states
    np.testing.assert_allclose(out.tracks[0].states, want, atol=1e-9)


def test_headings_are_interpolated_along_the_shorter_arc():
    # turning left through +-pi: 3.0 rad then -3.0 rad (0.283 rad apart the short way, not 6 the long way)
    out = resample_observed(_scene(0.2, 2, heading=lambda t: np.where(t < -0.1, 3.0, -3.0)), 0.1)
    mid = out.tracks[0].states[1, HEADING]
    assert abs(abs(mid) - np.pi) < 1e-9  # halfway between 3.0 and -3.0 the short way is +-pi


def test_no_state_is_made_up_across_a_gap_or_before_the_first_valid_step():
    coarse = _scene(0.2, 6)
    s = coarse.tracks[0].states
    s[0, VALID] = 0.0  # the oldest source step not observed
    s[3, VALID] = 0.0  # nor the one 0.4 s ago
    out = resample_observed(coarse, 0.1).tracks[0].states
    # new steps at -1.0 .. 0.0 s every 0.1 s; sources at -1.0, -0.8, ..., 0.0 s
    assert out[:, VALID].tolist() == [0, 0, 1, 1, 1, 0, 0, 0, 1, 1, 1]
    assert not out[out[:, VALID] < 0.5, :VALID].any()


def test_a_20_hz_scene_is_predicted_like_the_10_hz_one_it_was_made_from(example, predictor):
    scene = example.observed()
    c = scene.current_index

    def upsample(states):
        s = np.repeat(states, 2, axis=0)[: 2 * c + 1]  # steps 2k are the original ones
        s[1::2, :5] = 0.5 * (states[:-1, :5] + states[1:, :5])
        s[1::2, VALID] = np.minimum(states[:-1, VALID], states[1:, VALID])
        return s

    fast = replace(
        scene,
        dt_s=scene.dt_s / 2,
        current_index=2 * c,
        tracks=tuple(replace(t, states=upsample(t.states)) for t in scene.tracks),
    )
    for p, q in zip(predictor.predict(fast), predictor.predict(scene), strict=True):
        np.testing.assert_array_equal(p.trajectories, q.trajectories)
        np.testing.assert_array_equal(p.probabilities, q.probabilities)


@pytest.mark.parametrize("dt_s", [0.2, 0.05, 1 / 15])
def test_other_rates_predict_finite_trajectories_at_the_models_rate(dt_s, predictor):
    steps = int(round(1.0 / dt_s)) + 1
    (pred,) = predictor.predict(_scene(dt_s, steps))
    assert pred.trajectories.shape == (6, 80, 2) and np.isfinite(pred.trajectories).all()
    # 10 m/s along +x: the first step of every mode 0.1 s ahead is about 1 m ahead
    assert np.all(np.abs(pred.trajectories[:, 0, 0] - 1.0) < 0.6)


def test_scoring_a_scene_at_another_rate_is_refused_by_name(predictor):
    scene = _scene(0.2, 6)
    s = np.concatenate([scene.tracks[0].states, scene.tracks[0].states[-1:] + [2.0, 0, 0, 0, 0, 0]])
    with_future = replace(scene, tracks=(replace(scene.tracks[0], states=s),))
    with pytest.raises(InputError, match=r"^r: dt_s: 0.2 s between states: scoring needs the model's 0.1 s"):
        evaluate_predictor(predictor, [with_future], ["vehicle"])
