"""Reach disks centred ahead of the start point (``reach_center: extrapolated``): the cut, decoding with it, and the
target velocities the predictor hands to it."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

from densetnt_rt.errors import ConfigError
from densetnt_rt.goals import GoalBatch, GoalConfig, sample_goals
from densetnt_rt.pipeline import DecodeConfig, decode
from densetnt_rt.pipeline.reach import extrapolated_centres, reach_cut
from densetnt_rt.predictor import target_velocities
from densetnt_rt.vectorise import VectoriserConfig, vectorise_scene
from densetnt_rt.vectorise.frame import TargetFrame
from tests.runtime.test_reach import CountingBackend
from tests.scenes import straight_road_scene


def test_extrapolated_centres_follow_the_velocity():
    starts = np.array([[[1.0, 2.0], [0.0, 0.0]]])
    vel = np.array([[[0.0, 10.0], [-2.0, 1.0]]])
    np.testing.assert_allclose(extrapolated_centres(starts, vel, 3.0), [[[1.0, 32.0], [-6.0, 3.0]]])


def test_the_cut_keeps_the_disk_ahead_and_the_start_but_not_what_lies_between_or_behind():
    ys = [0.0, 4.0, 12.0, 30.0, 35.0, 37.0, -8.0]
    pts = np.array([[[0.0, y] for y in ys]], np.float32)
    goals = GoalBatch(pts, np.ones((1, len(ys)), bool), np.zeros(1, bool))
    starts, centres = np.zeros((1, 1, 2)), np.array([[[0.0, 30.0]]])
    sub, index, rows = reach_cut(goals, starts, np.array([[6.0]]), centres, start_radius_m=5.0)
    kept = sorted(float(y) for y in sub.points[0, sub.mask[0], 1])
    assert kept == [0.0, 4.0, 30.0, 35.0]  # the start's 5 m, the centre's 6 m; not 12, 37 or -8 m
    assert rows[0, 0, sub.mask[0]].all()
    np.testing.assert_array_equal(pts[0, index[0, sub.mask[0]]], sub.points[0, sub.mask[0]])


def _road():
    scene = replace(straight_road_scene(length_m=300.0), targets=("1",))
    vb, prepared = vectorise_scene(scene, VectoriserConfig())
    return vb, sample_goals(prepared, scene.targets, GoalConfig())


def test_decoding_with_extrapolated_disks_scores_fewer_candidates_and_picks_the_same_goals():
    vb, gb = _road()  # 10 m/s along the lane; the Gaussians peak at 30 / 50 / 80 m, where constant velocity is
    base = DecodeConfig(goals_per_stage=4, k=5, reach_m=5.0, reach_speed_factor=1.0)
    start_backend, ahead_backend = CountingBackend(), CountingBackend()
    around = decode(start_backend, vb, gb, np.array([10.0]), base)
    # radius 5 + 0.5 x 10 m/s x dt around 30 / 50 / 80 m: 20 / 15 / 20 m, where the Gaussians (sigma 2 m) have
    # only tails below e^-28 beyond; around the start point it takes 35 / 25 / 35 m to reach the same peaks
    ahead_cfg = replace(base, reach_center="extrapolated", reach_speed_factor=0.5)
    ahead = decode(ahead_backend, vb, gb, np.array([10.0]), ahead_cfg)
    assert all(a < s for a, s in zip(ahead_backend.goal_counts, start_backend.goal_counts))
    np.testing.assert_array_equal(ahead.stage_goals[0], around.stage_goals[0])  # the 3 s picks
    np.testing.assert_array_equal(ahead.goal_sets[:, 0], around.goal_sets[:, 0])  # the best set
    assert ahead.probabilities[0, 0] > 0.99 and around.probabilities[0, 0] > 0.99
    # (the fake's 8 s Gaussian ignores its prefix, where a real model's follows it, so a slow prefix's disk
    # ahead can miss the peak at 80 m that the lower-ranked sets reach around the start)


def test_the_3s_disk_goes_where_the_target_velocity_points():
    vb, gb = _road()
    cfg = DecodeConfig(goals_per_stage=3, k=3, reach_center="extrapolated", reach_speed_factor=0.5)
    speed = np.array([10.0])
    default = decode(CountingBackend(), vb, gb, speed, cfg)
    ahead = decode(CountingBackend(), vb, gb, speed, cfg, velocity_mps=np.array([[0.0, 10.0]]))
    np.testing.assert_array_equal(default.goal_sets, ahead.goal_sets)  # no velocity: the speed along +y
    assert (np.abs(ahead.goal_sets[0, :, 0, 1] - 30.0) < 3.0).all()
    # the same speed across the lane (+x): the disk around (30, 0) holds no candidate, so only the 5 m around
    # the target itself is scored at 3 s
    across = decode(CountingBackend(), vb, gb, speed, cfg, velocity_mps=np.array([[10.0, 0.0]]))
    assert (np.linalg.norm(across.goal_sets[0, :, 0], axis=-1) <= 5.0 + 1e-6).all()


def test_target_velocities_are_the_one_second_displacement_in_the_target_frame():
    rng = np.random.default_rng(3)
    now = np.zeros((5, 6))
    now[:, :2] = rng.normal(scale=50.0, size=(5, 2))
    now[:, 2] = rng.uniform(-np.pi, np.pi, 5)
    now[:, 3:5] = rng.normal(scale=8.0, size=(5, 2))
    now[:, 5] = 1.0
    got = target_velocities(now)
    for st, v in zip(now, got):
        frame = TargetFrame(st[:2].copy(), float(st[2]))
        np.testing.assert_allclose(v, frame.to_local(st[:2] + st[3:5]), atol=1e-9)
    east = np.array([[0.0, 0.0, 0.0, 7.0, 0.0, 1.0]])  # moving along its heading: +y of its frame
    np.testing.assert_allclose(target_velocities(east), [[0.0, 7.0]], atol=1e-12)


def test_an_unknown_reach_center_is_a_config_error():
    with pytest.raises(ConfigError, match=re.escape("reach_center must be one of ('start', 'extrapolated')")):
        DecodeConfig(reach_center="ahead")
