"""Reachable-candidate pruning: which candidates a stage scores, the packing round trip, and decoding with it."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

from densetnt_rt.errors import ConfigError
from densetnt_rt.goals import GoalBatch, GoalConfig, sample_goals
from densetnt_rt.pipeline import DecodeConfig, decode
from densetnt_rt.pipeline.reach import compact, reach_radius_m, reachable, scatter
from densetnt_rt.vectorise import VectoriserConfig, vectorise_scene
from tests.runtime.test_pipeline import GaussianBackend
from tests.scenes import straight_road_scene


def test_reach_radius_grows_with_speed_and_time():
    np.testing.assert_allclose(reach_radius_m(5.0, 2.0, np.array([[0.0, 10.0]]), 3.0), [[5.0, 65.0]])


def test_reach_radius_lets_a_standing_target_accelerate():
    # 2 m/s^2 from standstill covers 9 m in 3 s: without the term a stopped car could not get past 5 m
    np.testing.assert_allclose(reach_radius_m(5.0, 1.0, np.array([[0.0, 10.0]]), 3.0, 2.0), [[14.0, 44.0]])
    with pytest.raises(ConfigError, match=re.escape("reach_accel_mps2 must be >= 0")):
        DecodeConfig(reach_accel_mps2=-1.0)


def test_reachable_keeps_the_union_of_the_disks_around_the_start_points():
    pts = np.array([[[0.0, 0.0], [4.0, 0.0], [10.0, 0.0], [21.0, 0.0], [0.0, 0.0]]], np.float32)
    mask = np.array([[True, True, True, True, False]])
    keep = reachable(pts, mask, np.array([[[0.0, 0.0], [20.0, 0.0]]]), np.array([[5.0, 1.5]]))
    assert keep.tolist() == [[True, True, False, True, False]]  # the padded point at the origin stays out


def test_reachable_keeps_every_candidate_of_a_target_with_none_in_reach():
    pts = np.array([[[0.0, 0.0], [1.0, 0.0]], [[50.0, 0.0], [60.0, 0.0]]], np.float32)
    mask = np.ones((2, 2), bool)
    keep = reachable(pts, mask, np.zeros((2, 1, 2)), np.full((2, 1), 2.0))
    assert keep.tolist() == [[True, True], [True, True]]
    keep = reachable(pts, mask, np.zeros((2, 1, 2)), np.array([[0.5], [2.0]]))
    assert keep.tolist() == [[True, False], [True, True]]


def test_compact_then_scatter_puts_every_score_back_on_its_candidate():
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(3, 40, 2)).astype(np.float32)
    mask = rng.random((3, 40)) < 0.8
    keep = mask & (rng.random((3, 40)) < 0.5)
    keep[2] = False  # a target with nothing kept gets an all-padding row
    sub, index = compact(GoalBatch(pts, mask, np.zeros(3, bool)), keep)
    assert sub.points.shape[1] == keep.sum(1).max() and sub.mask.sum(1).tolist() == keep.sum(1).tolist()
    np.testing.assert_array_equal(sub.points[sub.mask], pts[keep])  # grid order kept
    lp = rng.normal(size=(3, 4, sub.points.shape[1])).astype(np.float32)
    full = scatter(lp, index, sub.mask, 40, -1e9)
    for b in range(3):
        np.testing.assert_array_equal(full[b][:, keep[b]], lp[b][:, sub.mask[b]])
        assert (full[b][:, ~keep[b]] == -1e9).all()


class CountingBackend(GaussianBackend):
    """The Gaussians tilted towards +y (no ties between mirror-image candidates), counting scored candidates."""

    def __init__(self):
        super().__init__()
        self.goal_counts: list[int] = []

    def score_goals(self, stage, goals, goal_mask, *rest):
        self.goal_counts.append(int(goal_mask.sum()))
        lp = super().score_goals(stage, goals, goal_mask, *rest).astype(np.float64)
        lp = np.where(goal_mask[:, None], lp + 0.05 * goals[:, None, :, 1], -1e9)
        return (lp - np.log(np.exp(lp).sum(-1, keepdims=True))).astype(np.float32)


def test_decoding_in_reach_scores_fewer_candidates_and_picks_the_same_goals():
    scene = replace(straight_road_scene(length_m=300.0), targets=("1", "2"))
    vb, prepared = vectorise_scene(scene, VectoriserConfig())
    gb = sample_goals(prepared, scene.targets, GoalConfig())
    speed = np.array([10.0, 10.0])
    base = DecodeConfig(goals_per_stage=4, k=5)
    full_backend, reach_backend = CountingBackend(), CountingBackend()
    full = decode(full_backend, vb, gb, speed, base)
    # reach 15 + 10 m/s x dt: 45 m at 3 s, 35 m at 5 s, 45 m at 8 s around the start points; the Gaussians
    # (sigma 2 m) peak 30, 20 and 30 m further on, so only their tails beyond 15 m (< e^-28) lie out of reach
    pruned = decode(reach_backend, vb, gb, speed, replace(base, reach_m=15.0, reach_speed_factor=1.0))
    assert all(r < f for r, f in zip(reach_backend.goal_counts, full_backend.goal_counts))
    np.testing.assert_array_equal(pruned.goal_sets, full.goal_sets)
    # the 5th set's probability (4e-9) comes from far tails, which each prefix's own reach drops
    np.testing.assert_allclose(pruned.probabilities, full.probabilities, rtol=1e-6, atol=1e-12)
    assert pruned.heatmap.shape == full.heatmap.shape


def test_decoding_in_a_short_reach_keeps_each_stage_near_its_start():
    scene = replace(straight_road_scene(length_m=300.0), targets=("1",))
    vb, prepared = vectorise_scene(scene, VectoriserConfig())
    gb = sample_goals(prepared, scene.targets, GoalConfig())
    cfg = DecodeConfig(goals_per_stage=3, k=3, reach_m=4.0, reach_speed_factor=1.0)
    out = decode(GaussianBackend(), vb, gb, np.array([2.0]), cfg)  # reach 10 / 8 / 10 m, peaks at 30 / 50 / 80 m
    g = out.goal_sets[0]  # (K, 3, 2)
    assert (np.linalg.norm(g[:, 0], axis=-1) <= 10.0 + 1e-6).all()
    v1 = np.maximum(2.0, np.linalg.norm(g[:, 0], axis=-1) / 3.0)
    assert (np.linalg.norm(g[:, 1] - g[:, 0], axis=-1) <= 4.0 + 2.0 * v1 + 1e-6).all()


def test_the_acceleration_term_widens_every_stage_of_decoding():
    scene = replace(straight_road_scene(length_m=300.0), targets=("1",))
    vb, prepared = vectorise_scene(scene, VectoriserConfig())
    gb = sample_goals(prepared, scene.targets, GoalConfig())
    cfg = DecodeConfig(goals_per_stage=3, k=3, reach_m=4.0, reach_speed_factor=1.0)
    plain, accel = CountingBackend(), CountingBackend()
    decode(plain, vb, gb, np.array([0.0]), cfg)  # standing: 4 m around the target at 3 s
    decode(accel, vb, gb, np.array([0.0]), replace(cfg, reach_accel_mps2=2.0))  # 13 m at 3 s, +4 m at 5 s, +9 m at 8 s
    assert all(a > p for a, p in zip(accel.goal_counts, plain.goal_counts))


def test_negative_reach_is_a_config_error():
    with pytest.raises(ConfigError, match="reach_m"):
        DecodeConfig(reach_m=-1.0)


def test_a_reach_within_the_refine_radius_is_a_config_error():
    # a refined goal lies within refine_radius_m of its candidate: a smaller reach could leave a prefix no candidate
    with pytest.raises(ConfigError, match="reach_m must exceed refine_radius_m"):
        DecodeConfig(reach_m=1.0, refine_radius_m=1.5)
    DecodeConfig(reach_m=0.0, refine_radius_m=1.5)  # no pruning: fine
