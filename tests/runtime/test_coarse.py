"""Coarse-to-fine goal scoring (``decode.coarse_stride``): every candidate is stood for by a scored one near it,
the stages score only those, and the chosen goals end on the fine lattice's best cells."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from densetnt_rt.goals import GoalConfig, sample_goals
from densetnt_rt.pipeline import DecodeConfig, decode
from densetnt_rt.pipeline.coarse import coarse_lattice
from densetnt_rt.vectorise import VectoriserConfig, vectorise_scene
from tests.runtime.test_pipeline import GaussianBackend
from tests.scenes import straight_road_scene


def _cells(seed: int) -> np.ndarray:
    """(N, 2) int64 distinct cells: a holed blob, a one-cell strip on odd coordinates, a lone odd cell."""
    rng = np.random.default_rng(seed)
    xs, ys = np.meshgrid(np.arange(-7, 8), np.arange(-5, 6), indexing="ij")
    blob = np.stack([xs.ravel(), ys.ravel()], 1)[rng.random(xs.size) < 0.7]
    strip = np.stack([np.arange(20, 31), np.full(11, 13)], 1)  # y = 13: no even row within one cell
    cells = np.concatenate([blob, strip, [[41, 41]]]) + rng.integers(-3, 4, size=2)
    return cells[rng.permutation(len(cells))].astype(np.int64)


@pytest.mark.parametrize("stride", [2, 3])
@pytest.mark.parametrize("seed", range(3))
def test_every_candidate_is_stood_for_by_a_scored_one_within_its_window(stride, seed):
    cells = _cells(seed)
    g = len(cells)
    padded = np.zeros((1, g + 4, 2), np.int64)
    padded[0, :g] = cells
    mask = np.arange(g + 4)[None] < g
    cl = coarse_lattice(padded, mask, stride)
    on_sub = (cells % stride == 0).all(axis=1)
    assert cl.scored[0, :g][on_sub].all()  # the sub-lattice's cells are always scored
    assert not cl.scored[0, g:].any()  # padding never
    parent = cl.parent[0, :g]
    assert cl.scored[0, parent].all()
    assert (np.abs(cells - cells[parent]).max(axis=1) <= stride // 2).all()
    fringe = cl.scored[0, :g] & ~on_sub  # scored for want of a sub-lattice cell around them
    assert fringe.any()  # the strip and the lone cell
    assert (parent[fringe] == np.flatnonzero(fringe)).all()
    window = cl.window(np.arange(g + 4)[None])[0]
    assert (window[:g, 0] == np.arange(g)).all() and (window[g:] == -1).all()
    for i in range(g):
        inside = window[i][window[i] >= 0]
        near = np.flatnonzero(np.abs(cells - cells[i]).max(axis=1) <= stride // 2)
        assert sorted(inside.tolist()) == near.tolist()  # exactly the candidates within the window
        if not cl.scored[0, i]:  # a fine cell's parent: the nearest sub-lattice cell of its window
            d = ((cells[inside[on_sub[inside]]] - cells[i]) ** 2).sum(1)
            assert ((cells[parent[i]] - cells[i]) ** 2).sum() == d.min()
    heat = np.where(cl.scored, np.random.default_rng(seed).random(g + 4), 0.0)
    np.testing.assert_allclose(cl.spread(heat).sum(), heat.sum())  # each scored cell's mass shared out


class OddPeakBackend(GaussianBackend):
    """Gaussian goal scores peaked on odd cells (x = 1 m, 31 / 51 / 81 m ahead), recording each call's width."""

    def __init__(self) -> None:
        super().__init__()
        self.asked: list[int] = []

    def score_goals(self, stage, goals, goal_mask, feats, pmask, ctx, prefixes, prefix_mask):
        self.asked.append(goals.shape[1])  # the candidates the graph runs over, padding included
        ahead = np.array([31.0, 51.0, 81.0])[int(stage[0])]
        d2 = ((goals - np.array([1.0, ahead])) ** 2).sum(-1)[:, None, :]
        d2 = np.broadcast_to(d2, (goals.shape[0], prefixes.shape[1], goals.shape[1]))
        logit = np.where(goal_mask[:, None], -d2.astype(np.float64) / 8.0, -1e9)
        top = logit.max(-1, keepdims=True)
        return (logit - top - np.log(np.exp(logit - top).sum(-1, keepdims=True))).astype(np.float32)


def test_a_coarse_decode_scores_a_fraction_and_finds_the_fine_peaks():
    scene = replace(straight_road_scene(length_m=300.0), targets=("1",))
    vb, prepared = vectorise_scene(scene, VectoriserConfig())
    gb = sample_goals(prepared, scene.targets, GoalConfig())
    assert gb.cells is not None
    runs = {}
    for stride in (1, 2):
        backend = OddPeakBackend()
        cfg = DecodeConfig(goals_per_stage=4, k=4, reach_m=0.0, coarse_stride=stride)
        runs[stride] = (decode(backend, vb, gb, np.array([10.0]), cfg), backend.asked)
    (fine, fine_asked), (coarse, coarse_asked) = runs[1], runs[2]
    assert max(coarse_asked[:3]) < 0.4 * max(fine_asked)  # the stages score about a quarter
    np.testing.assert_array_equal(fine.goal_sets[0, 0], [[1.0, 31.0], [1.0, 51.0], [1.0, 81.0]])
    np.testing.assert_array_equal(coarse.goal_sets[0, 0], fine.goal_sets[0, 0])  # refined onto the odd peaks
    np.testing.assert_allclose(coarse.heatmap.sum(), 1.0, rtol=1e-6)
    hot = fine.heatmap[0] > 1e-3
    assert hot.sum() > 8 and (coarse.heatmap[0, hot] > 0).all()  # spread over the fine cells, not only the coarse
    near = np.linalg.norm(gb.points[0] - [1.0, 81.0], axis=1) < 4.0
    np.testing.assert_allclose(coarse.heatmap[0, near].sum(), fine.heatmap[0, near].sum(), rtol=0.1)


def test_without_lattice_cells_a_coarse_config_decodes_every_candidate():
    scene = replace(straight_road_scene(length_m=300.0), targets=("1",))
    vb, prepared = vectorise_scene(scene, VectoriserConfig())
    gb = sample_goals(prepared, scene.targets, GoalConfig())
    out = []
    for goals, stride in ((replace(gb, cells=None), 2), (gb, 1)):
        out.append(
            decode(OddPeakBackend(), vb, goals, np.array([10.0]), DecodeConfig(reach_m=0.0, coarse_stride=stride))
        )
    np.testing.assert_array_equal(out[0].goal_sets, out[1].goal_sets)


def test_a_candidate_off_the_lattice_stands_for_itself():
    cells = _cells(0)
    g = len(cells)
    padded = np.zeros((1, g + 1, 2), np.int64)
    padded[0, :g] = cells
    padded[0, g] = cells[0]  # a target's own position: its "cell" collides with a real one and is never read
    mask = np.ones((1, g + 1), bool)
    on = mask.copy()
    on[0, g] = False
    cl = coarse_lattice(padded, mask, 2, on)
    assert cl.scored[0, g] and cl.parent[0, g] == g
    assert (cl.parent[0, :g] != g).all()  # no lattice cell is stood for by it
    window = cl.window(np.array([[g, 0]]))[0]
    assert window[0, 0] == g and (window[0, 1:] == -1).all()
    assert g not in window[1]  # nor is it in a lattice cell's window
