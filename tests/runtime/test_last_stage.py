"""The 8 s stage scores its N^2 prefixes best first and stops once no unscored prefix can change the top K:
the result must equal scoring every prefix, whatever the scores, K, N and set suppression."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import densetnt_rt.pipeline.pipeline as pipeline
from densetnt_rt.goals import GoalBatch, GoalConfig, sample_goals
from densetnt_rt.pipeline import DecodeConfig, decode, top_k_sets
from densetnt_rt.pipeline.reach import reach_cut, renormalise_rows
from densetnt_rt.vectorise import VectoriserConfig, vectorise_scene
from tests.runtime.test_pipeline import GaussianBackend
from tests.scenes import straight_road_scene


def _hash(x: np.ndarray, seed: int) -> np.ndarray:
    """(...) floats in [0, 1) that change with every coordinate of ``x`` (..., 2) and with ``seed``."""
    v = np.sin(x[..., 0] * 12.9898 + x[..., 1] * 78.233 + seed * 37.719) * 43758.5453
    return v - np.floor(v)


class PrefixBackend(GaussianBackend):
    """Each 8 s row scores a two-peaked mixture whose peaks, widths and weights depend on its prefix (a
    pseudo-random function of the prefix goals), so which sets win is different for every prefix."""

    def __init__(self, seed: int):
        super().__init__()
        self.seed = seed
        self.prefixes_scored = 0

    def score_goals(self, stage, goals, goal_mask, feats, pmask, ctx, prefixes, prefix_mask):
        if int(stage[0]) < 2:
            lp = super().score_goals(stage, goals, goal_mask, feats, pmask, ctx, prefixes, prefix_mask)
            return lp + 0.3 * np.sin(goals[:, None, :, 1] * 0.7 + self.seed)[..., :]  # not normalised: fine
        self.calls.append((2, prefixes.shape))
        self.prefixes_scored += prefixes.shape[1]
        p5 = prefixes[:, :, 1].astype(np.float64)  # (B, M, 2)
        u = [_hash(p5, self.seed + i) for i in range(5)]
        c1 = p5 + np.stack([4 * u[0] - 2, 15 + 25 * u[1]], -1)
        c2 = p5 + np.stack([6 * u[2] - 3, 10 + 35 * u[3]], -1)
        d1 = ((goals[:, None] - c1[:, :, None]) ** 2).sum(-1)
        d2 = ((goals[:, None] - c2[:, :, None]) ** 2).sum(-1)
        w = (0.2 + 0.6 * u[4])[..., None]
        logit = np.logaddexp(np.log(w) - d1 / 6.0, np.log1p(-w) - d2 / 20.0)
        logit = np.where(goal_mask[:, None], logit, -1e9)
        return (logit - np.log(np.exp(logit).sum(-1, keepdims=True))).astype(np.float32)


def _decode(monkeypatch, cfg: DecodeConfig, seed: int, every: bool):
    scene = replace(straight_road_scene(length_m=300.0), targets=("1", "2"))
    vb, prepared = vectorise_scene(scene, VectoriserConfig())
    gb = sample_goals(prepared, scene.targets, GoalConfig())
    backend = PrefixBackend(seed)
    with monkeypatch.context() as m:
        if every:
            m.setattr(pipeline, "FIRST_PREFIXES", 10**6)  # every prefix in the first call
        out = decode(backend, vb, gb, np.array([10.0, 4.0]), cfg)
    return out, backend.prefixes_scored


CASES = [
    dict(goals_per_stage=6, k=6, set_nms_radius_m=5.0),
    dict(goals_per_stage=6, k=6, set_nms_radius_m=0.0, goal_score="point"),
    dict(goals_per_stage=4, k=3, set_nms_radius_m=2.0),
    dict(goals_per_stage=3, k=6, set_nms_radius_m=60.0),  # few distinct sets: suppressed ones fill in
    dict(goals_per_stage=6, k=6, set_nms_radius_m=5.0, reach_m=0.0),
]


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("case", CASES)
def test_stopping_early_gives_the_sets_of_scoring_every_prefix(monkeypatch, case, seed):
    cfg = DecodeConfig(**case)
    early, n_early = _decode(monkeypatch, cfg, seed, every=False)
    every, n_every = _decode(monkeypatch, cfg, seed, every=True)
    assert n_every == 2 * cfg.goals_per_stage**2
    np.testing.assert_array_equal(early.goal_sets, every.goal_sets)
    np.testing.assert_allclose(early.log_scores, every.log_scores, rtol=1e-6)  # each call normalises its own union
    np.testing.assert_array_equal(early.trajectories, every.trajectories)
    scored = early.stage_goals[2] >= 0
    np.testing.assert_array_equal(early.stage_goals[2][scored], every.stage_goals[2][scored])
    assert (early.stage_goals[2][~scored] == -1).all()
    assert scored.reshape(scored.shape[:2] + (-1,)).any(-1).sum() == n_early  # the prefixes scored, per target


def test_it_stops_early_when_the_best_prefixes_settle_the_top_k(monkeypatch):
    counts = [_decode(monkeypatch, DecodeConfig(**CASES[0]), seed, every=False)[1] for seed in range(4)]
    assert min(counts) < 2 * 36  # some target stopped before the last prefix


def test_a_set_filled_in_for_lack_of_distinct_sets_does_not_settle_the_ranking():
    finals = np.array([[[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [10.0, 0.0]]])  # target 0: 2nd set is a fill-in
    scores = np.log(np.array([[0.5, 0.4], [0.5, 0.4]]))
    _, ranked, kept = top_k_sets(scores, finals, 2, np.array([3.0, 3.0]), with_kept=True)
    np.testing.assert_array_equal(ranked, scores)
    assert kept.tolist() == [1, 2]
    settled = pipeline._settled(kept, ranked, np.log(np.array([0.3, 0.3])))
    assert settled.tolist() == [False, True]
    assert not pipeline._settled(kept[1:], ranked[1:], np.log(np.array([0.45])))[0]


def test_each_row_is_normalised_over_its_own_reach():
    pts = np.array([[[0.0, 0.0], [3.0, 0.0], [10.0, 0.0], [0.0, 0.0]]], np.float32)
    goals = GoalBatch(pts, np.array([[True, True, True, False]]), np.zeros(1, bool))
    starts = np.array([[[0.0, 0.0], [10.0, 0.0], [100.0, 0.0]]])
    sub, index, rows = reach_cut(goals, starts, np.array([[4.0, 1.0, 1.0]]))
    assert index[0].tolist() == [0, 1, 2]  # the padding point is never scored
    assert rows[0].tolist() == [[True, True, False], [False, False, True], [True, True, True]]
    rows = np.concatenate([rows, np.zeros((1, 3, 1), bool)], axis=2)  # the padding column back, unscored
    lp = np.log(np.array([[[0.2, 0.3, 0.5, 1e-9]] * 3]))
    out = renormalise_rows(lp, rows, -1e9)
    np.testing.assert_allclose(np.exp(out[0, 0, :2]), [0.4, 0.6], rtol=1e-6)
    np.testing.assert_allclose(out[0, 1, 2], 0.0, atol=1e-6)
    np.testing.assert_allclose(np.exp(out[0, 2, :3]), [0.2, 0.3, 0.5], rtol=1e-6)  # nothing in reach: all
    assert (out[rows == False] == -1e9).all()  # noqa: E712
