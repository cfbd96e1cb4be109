"""Kinematic baselines: constant velocity is exact on a straight constant-speed track; the fan has K modes."""

from __future__ import annotations

import numpy as np

from densetnt_rt.baselines import BaselinePredictor, rollout
from tests.scenes import straight_road_scene


def test_constant_velocity_reproduces_a_constant_velocity_track():
    scene = straight_road_scene(heading_rad=0.7)
    (pred,) = BaselinePredictor("constant_velocity").predict(scene)
    gt = scene.track("1").states[11:91, :2]
    np.testing.assert_allclose(pred.trajectories[0], gt, atol=1e-9)
    assert pred.probabilities.tolist() == [1.0]


def test_fan_has_six_modes_that_sum_to_one_and_turn_both_ways():
    scene = straight_road_scene()
    (pred,) = BaselinePredictor("cv_fan").predict(scene)
    assert pred.trajectories.shape == (6, 80, 2)
    assert abs(pred.probabilities.sum() - 1.0) < 1e-12
    final_y = pred.trajectories[:, -1, 1] - scene.track("1").states[10, 1]
    assert final_y.max() > 5.0 and final_y.min() < -5.0


def test_rollout_quarter_circle():
    # 1 m/s with yaw rate pi/2 per 10 s for 10 s: a quarter circle of radius 20/pi
    traj = rollout(np.zeros(2), 0.0, 1.0, np.array([np.pi / 20]), np.array([1.0]), 1000, 0.01)
    r = 20 / np.pi
    np.testing.assert_allclose(traj[0, -1], [r, r], atol=0.02)
