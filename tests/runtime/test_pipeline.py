"""NMS, goal-set ranking and the three-stage decode against hand-computed cases and a fake backend."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from densetnt_rt.goals import GoalConfig, sample_goals
from densetnt_rt.pipeline import DecodeConfig, decode, joint_log_scores, mode_probabilities, nms_goals, top_k_sets
from densetnt_rt.vectorise import VectoriserConfig, vectorise_scene
from tests.scenes import straight_road_scene


def test_nms_keeps_the_best_and_suppresses_its_neighbours():
    pts = np.array([[[0.0, 0.0], [1.0, 0.0], [5.0, 0.0], [5.5, 0.0], [20.0, 0.0]]])
    p = np.array([[0.30, 0.25, 0.2, 0.15, 0.10]])
    idx, score = nms_goals(np.log(p), pts, np.ones((1, 5), bool), 3, np.array([2.0]), score="point")
    assert idx.tolist() == [[0, 2, 4]]
    np.testing.assert_allclose(np.exp(score), [[0.30, 0.2, 0.10]])
    _, mass = nms_goals(np.log(p), pts, np.ones((1, 5), bool), 3, np.array([2.0]), score="mass")
    np.testing.assert_allclose(np.exp(mass), [[0.55, 0.35, 0.10]])


def test_nms_takes_suppressed_goals_when_nothing_else_is_left_and_flags_missing_ones():
    pts = np.array([[[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [0.0, 0.0]]])
    mask = np.array([[True, True, True, False]])
    lp = np.log(np.array([[0.5, 0.3, 0.2, 1e-9]]))
    idx, score = nms_goals(lp, pts, mask, 4, np.array([5.0]), score="point")
    assert idx[0, :3].tolist() == [0, 1, 2]
    assert np.isfinite(score[0, :3]).all() and score[0, 3] == -np.inf


def test_nms_takes_the_suppressed_goals_best_first():
    # one pick suppresses everything; the rest are then taken by probability, not by index
    pts = np.zeros((1, 4, 2))
    lp = np.log(np.array([[0.4, 0.1, 0.3, 0.2]]))
    for score in ("point", "mass"):
        idx, s = nms_goals(lp, pts, np.ones((1, 4), bool), 4, np.array([5.0]), score=score)
        assert idx.tolist() == [[0, 2, 3, 1]]
        expected = [1.0, 0.3, 0.2, 0.1] if score == "mass" else [0.4, 0.3, 0.2, 0.1]
        np.testing.assert_allclose(np.exp(s[0]), expected)


def test_joint_score_is_the_product_of_stage_probabilities():
    s0 = np.log(np.array([[0.6, 0.4]]))
    s1 = np.log(np.array([[[0.7, 0.3], [0.5, 0.5]]]))
    s2 = np.log(np.full((1, 2, 2, 2), 0.5))
    s2[0, 1, 0, 1] = np.log(0.9)
    j = np.exp(joint_log_scores(s0, s1, s2))
    assert j[0, 0, 0, 0] == pytest.approx(0.6 * 0.7 * 0.5)
    assert j[0, 1, 0, 1] == pytest.approx(0.4 * 0.5 * 0.9)


def test_top_k_honours_k_and_suppresses_sets_with_the_same_final_goal():
    joint = np.log(np.array([[0.4, 0.3, 0.2, 0.1]]))
    finals = np.array([[[0.0, 0.0], [0.5, 0.0], [10.0, 0.0], [20.0, 0.0]]])
    idx, _ = top_k_sets(joint, finals, 2, np.array([0.0]))
    assert idx.tolist() == [[0, 1]]
    idx, sc = top_k_sets(joint, finals, 2, np.array([1.0]))
    assert idx.tolist() == [[0, 2]]
    idx, _ = top_k_sets(joint, finals, 4, np.array([100.0]))  # too few distinct: suppressed ones fill in
    assert idx.tolist() == [[0, 1, 2, 3]]
    np.testing.assert_allclose(mode_probabilities(np.log(np.array([[0.3, 0.1]]))), [[0.75, 0.25]])


class GaussianBackend:
    """A fake backend: goals scored by a Gaussian around a point ahead that depends on the stage; the
    completer draws straight lines through the three goals. Shapes follow densetnt_rt.backend."""

    def __init__(self, steps: int = 80):
        self.steps = steps
        self.calls: list[tuple[int, tuple]] = []

    def encode(self, vectors, vector_mask, polyline_mask, poses):
        b, p = polyline_mask.shape
        return np.zeros((b, 3, p, 4), np.float32), np.zeros((b, 3, 4), np.float32)

    def score_goals(self, stage, goals, goal_mask, feats, pmask, ctx, prefixes, prefix_mask):
        self.calls.append((int(stage[0]), prefixes.shape))
        ahead = np.array([30.0, 50.0, 80.0])[int(stage[0])]
        d2 = ((goals - np.array([0.0, ahead])) ** 2).sum(-1)[:, None, :]  # (B, 1, G)
        d2 = np.broadcast_to(d2, (goals.shape[0], prefixes.shape[1], goals.shape[1]))  # (B, M, G)
        logit = np.where(goal_mask[:, None], -d2.astype(np.float64) / 8.0, -1e9)
        top = logit.max(-1, keepdims=True)  # candidates far from the peak must not underflow to log(0)
        return (logit - top - np.log(np.exp(logit - top).sum(-1, keepdims=True))).astype(np.float32)

    def complete(self, goal_sets, feats, pmask, ctx):
        t = np.arange(1, self.steps + 1) / 10.0
        b, z = goal_sets.shape[:2]
        knots_t = np.array([0.0, 3.0, 5.0, 8.0])
        out = np.zeros((b, z, self.steps, 2), np.float32)
        for bi in range(b):
            for zi in range(z):
                knots = np.concatenate([[[0.0, 0.0]], goal_sets[bi, zi]])
                out[bi, zi, :, 0] = np.interp(t, knots_t, knots[:, 0])
                out[bi, zi, :, 1] = np.interp(t, knots_t, knots[:, 1])
        return out


def test_three_stage_decode_calls_and_shapes():
    scene = replace(straight_road_scene(length_m=300.0), targets=("1", "2"))
    vb, prepared = vectorise_scene(scene, VectoriserConfig())
    gb = sample_goals(prepared, scene.targets, GoalConfig())
    backend = GaussianBackend()
    cfg = DecodeConfig(goals_per_stage=4, k=5, reach_m=0.0)  # every candidate
    out = decode(backend, vb, gb, np.array([10.0, 5.0]), cfg)
    stages = [c[0] for c in backend.calls]
    firsts = [i for i, st in enumerate(stages) if st == 0]
    assert len(firsts) == 2 and firsts[0] == 0  # target by target
    for a, b in zip(firsts, firsts[1:] + [len(stages)]):
        calls = backend.calls[a:b]
        assert [c[0] for c in calls[:2]] == [0, 1] and all(c[0] == 2 for c in calls[2:])
        assert [c[1][1] for c in calls[:3]] == [1, 4, 6]  # M = 1, N, then the 6 best of the N^2 prefixes
        assert sum(c[1][1] for c in calls[2:]) <= 16
    assert out.trajectories.shape == (2, 5, 80, 2) and out.goal_sets.shape == (2, 5, 3, 2)
    np.testing.assert_allclose(out.probabilities.sum(1), 1.0)
    assert (np.diff(out.log_scores, axis=1) <= 1e-12).all()  # ranked best first
    # the best set sits at the three Gaussian centres (on the grid, inside the lane)
    np.testing.assert_allclose(out.goal_sets[0, 0], [[0.0, 30.0], [0.0, 50.0], [0.0, 80.0]])
    np.testing.assert_allclose(out.trajectories[0, 0, -1], [0.0, 80.0])
    assert out.heatmap.shape == gb.mask.shape
    assert out.heatmap[0].argmax() == int(np.flatnonzero((gb.points[0] == [0.0, 80.0]).all(1))[0])


def test_decode_ranking_is_the_product_of_stage_scores():
    scene = straight_road_scene(length_m=300.0)
    vb, prepared = vectorise_scene(scene, VectoriserConfig())
    gb = sample_goals(prepared, scene.targets, GoalConfig())
    cfg = DecodeConfig(goals_per_stage=3, k=4, goal_score="point", set_nms_radius_m=0.0)
    out = decode(GaussianBackend(), vb, gb, np.array([10.0]), cfg)
    sel0, sel1, sel2 = out.stage_goals
    backend = GaussianBackend()
    pts = gb.points[0]
    for kk in range(cfg.k):
        # recompute each kept set's joint probability from the fake backend's stage distributions
        total = 0.0
        for stage, goal in enumerate(out.goal_sets[0, kk]):
            lp = backend.score_goals(
                np.array([stage]),
                gb.points,
                gb.mask,
                None,
                None,
                None,
                np.zeros((1, 1, 2, 2), np.float32),
                np.zeros((1, 1, 2), bool),
            )[0, 0]
            total += lp[int(np.flatnonzero((pts == goal).all(1))[0])]
        assert out.log_scores[0, kk] == pytest.approx(total, rel=1e-5)


def test_a_batch_decodes_target_by_target_as_each_target_alone():
    scene = replace(straight_road_scene(length_m=300.0), targets=("1", "2"))
    vb, prepared = vectorise_scene(scene, VectoriserConfig())
    gb = sample_goals(prepared, scene.targets, GoalConfig())
    cfg = DecodeConfig(goals_per_stage=4, k=5)
    backend = GaussianBackend()
    whole = decode(backend, vb, gb, np.array([10.0, 5.0]), cfg)
    stages = [c[0] for c in backend.calls]
    second = stages.index(0, 1)  # the second target starts over at 3 s
    assert stages[:2] == stages[second : second + 2] == [0, 1] and 0 not in stages[second + 1 :]
    assert all(c[1][0] == 1 for c in backend.calls)
    for t, speed in enumerate((10.0, 5.0)):
        alone = decode(GaussianBackend(), vb.row(t), gb.take(t), np.array([speed]), cfg)
        g = alone.heatmap.shape[1]
        assert g == int(gb.mask[t].sum())  # trimmed to its own candidates
        np.testing.assert_array_equal(whole.goal_sets[t], alone.goal_sets[0])
        np.testing.assert_array_equal(whole.probabilities[t], alone.probabilities[0])
        np.testing.assert_array_equal(whole.heatmap[t, :g], alone.heatmap[0])
        assert (whole.heatmap[t, g:] == 0).all()
        for i in range(3):
            np.testing.assert_array_equal(whole.stage_goals[i][t], alone.stage_goals[i][0])


def test_refined_goals_move_towards_a_peak_between_grid_points():
    from densetnt_rt.pipeline.nms import refine_goals

    xy = np.stack(np.meshgrid(np.arange(-5.0, 6.0), np.arange(-5.0, 6.0)), -1).reshape(1, -1, 2)  # 1 m grid
    peak = np.array([0.4, -0.3])
    lp = -((xy[0] - peak) ** 2).sum(1) / (2 * 0.6**2)
    lp = (lp - np.log(np.exp(lp).sum()))[None]
    mask = np.ones(lp.shape, bool)
    mask[0, -1] = False  # padding
    pick = int(np.argmax(lp[0]))
    idx = np.array([[pick, xy.shape[1] - 1]])
    out = refine_goals(lp[None], xy, mask, idx[None], 1.5)[0]  # one target, one score row
    assert np.linalg.norm(out[0, 0] - peak) < 0.5 * np.linalg.norm(xy[0, pick] - peak)
    np.testing.assert_array_equal(out[0, 1], xy[0, -1])  # the padding pick stays put
    same = refine_goals(lp[None], xy, mask, idx[None], 0.1)[0]  # nothing but the pick within the radius
    np.testing.assert_allclose(same[0, 0], xy[0, pick])


def _two_targets_both_ways(cfg: DecodeConfig, speed: np.ndarray):
    """Two targets of a straight road decoded target by target and in one padded call per stage: (one by one,
    batched, the batched backend's calls (stage, prefix shape))."""
    scene = replace(straight_road_scene(length_m=300.0), targets=("1", "2"))
    vb, prepared = vectorise_scene(scene, VectoriserConfig())
    gb = sample_goals(prepared, scene.targets, GoalConfig())
    one_by_one = decode(GaussianBackend(), vb, gb, speed, cfg)
    backend = GaussianBackend()
    return one_by_one, decode(backend, vb, gb, speed, cfg, batched=True), backend.calls


def test_one_padded_call_per_stage_decodes_like_target_by_target():
    one_by_one, batched, calls = _two_targets_both_ways(DecodeConfig(goals_per_stage=4, k=5), np.array([10.0, 5.0]))
    stages = [c[0] for c in calls]
    assert stages[:3] == [0, 1, 2] and set(stages[3:]) <= {2} and all(c[1][0] == 2 for c in calls)
    np.testing.assert_allclose(batched.goal_sets, one_by_one.goal_sets, atol=1e-5)
    np.testing.assert_allclose(batched.probabilities, one_by_one.probabilities, atol=1e-6)
    np.testing.assert_allclose(batched.trajectories, one_by_one.trajectories, atol=1e-4)


def test_a_batch_scores_its_unsettled_targets_only_and_decodes_like_target_by_target():
    """In one padded call per stage, a target whose top K is settled after the 8 s stage's first call drops out
    of the next call (one target left), and every target still decodes as it does on its own."""
    one_by_one, batched, calls = _two_targets_both_ways(DecodeConfig(goals_per_stage=3, k=2), np.array([12.0, 0.5]))
    last = [shape for stage, shape in calls if stage == 2]
    assert [s[0] for s in last] == [2, 1]  # both targets, then the unsettled one alone
    np.testing.assert_allclose(batched.goal_sets, one_by_one.goal_sets, atol=1e-5)
    np.testing.assert_allclose(batched.probabilities, one_by_one.probabilities, atol=1e-6)
    np.testing.assert_allclose(batched.heatmap, one_by_one.heatmap, atol=1e-6)
    for a, b in zip(batched.stage_goals, one_by_one.stage_goals):
        np.testing.assert_array_equal(a, b)
