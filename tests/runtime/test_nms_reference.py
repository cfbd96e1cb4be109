"""NMS and goal-set ranking against plain-Python references written from their definitions (not against another
path of the same module): greedy NMS with mass or point scores, and the best K of the N^3 goal sets."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from densetnt_rt.pipeline import nms_goals
from densetnt_rt.pipeline.ranking import joint_log_scores, top_k_sets


def reference_nms(
    lp: list[float], pts: list[tuple[float, float]], real: list[bool], n: int, radius: float, score: str
) -> tuple[list[int], list[float]]:
    """Take the most probable free candidate, score it (the probability of the free candidates within ``radius``,
    itself included, or its own), mark those suppressed; when none is free, take the best unselected real one
    (scored by its own probability); -inf once no real candidate is left."""
    free = [ok for ok in real]
    chosen: list[int] = []
    picks, scores = [], []
    for _ in range(n):
        cands = [i for i in range(len(lp)) if free[i]]
        fallback = not cands
        if fallback:
            cands = [i for i in range(len(lp)) if real[i] and i not in chosen]
        if not cands:
            picks.append(0)
            scores.append(-math.inf)
            continue
        best = max(cands, key=lambda i: (lp[i], -i))
        near = [i for i in range(len(lp)) if math.dist(pts[i], pts[best]) <= radius]
        if score == "mass" and not fallback:
            mass = sum(math.exp(lp[i]) for i in near if free[i] or i == best)
            scores.append(math.log(mass))
        else:
            scores.append(lp[best])
        for i in near:
            free[i] = False
        free[best] = False
        chosen.append(best)
        picks.append(best)
    return picks, scores


@pytest.mark.parametrize("score", ["mass", "point"])
@pytest.mark.parametrize("seed", range(50))  # 50 x 4 rows = 200 cases per score
def test_nms_matches_the_greedy_definition(score, seed):
    rng = np.random.default_rng(seed)
    r, g, n = 4, 60, 6
    pts = rng.uniform(0.0, 12.0, (r, g, 2))  # not on a lattice: no distance ties at the radius (float32 there)
    lp = rng.normal(0.0, 1.5, (r, g))
    lp -= np.log(np.exp(lp).sum(1, keepdims=True))
    mask = rng.random((r, g)) < 0.8
    mask[3, 4:] = False  # fewer real candidates than picks
    radius = np.array([1.0, 2.5, 6.0, 1.0])  # row 2: everything suppressed after a few picks (fallback)
    idx, out = nms_goals(lp, pts, mask, n, radius, score)
    for row in range(r):
        want_idx, want_score = reference_nms(
            list(lp[row]), [tuple(p) for p in pts[row]], list(mask[row]), n, float(radius[row]), score
        )
        real_picks = [k for k, s in enumerate(want_score) if s > -math.inf]
        assert [int(idx[row, k]) for k in real_picks] == [want_idx[k] for k in real_picks]
        np.testing.assert_allclose(out[row], want_score, rtol=1e-6, atol=1e-6)


def reference_top_k(joint: np.ndarray, final_goals: np.ndarray, k: int, radius: float) -> list[int]:
    """Best-first over all sets: keep a set unless its 8 s goal lies within ``radius`` of a kept set's; when fewer
    than ``k`` survive, the best of the skipped ones fill up, and the result is listed in score order."""
    order = sorted(range(len(joint)), key=lambda z: (-joint[z], z))
    keep = []
    for z in order:
        if len(keep) == k:
            break
        if radius > 0 and any(math.dist(final_goals[z], final_goals[q]) <= radius for q in keep):
            continue
        keep.append(z)
    for z in order:
        if len(keep) == k:
            break
        if z not in keep:
            keep.append(z)
    return sorted(keep, key=lambda z: (-joint[z], z))


@pytest.mark.parametrize("radius", [0.0, 2.0, 9.0])
@pytest.mark.parametrize("seed", range(70))  # 210 cases
def test_top_k_sets_are_the_best_k_of_all_goal_sets(radius, seed):
    rng = np.random.default_rng(100 + seed)
    n, k = int(rng.integers(2, 6)), int(rng.integers(1, 7))
    k = min(k, n**3)
    s0 = rng.normal(size=(1, n))
    s1 = rng.normal(size=(1, n, n))
    s2 = rng.normal(size=(1, n, n, n))
    joint = joint_log_scores(s0, s1, s2).reshape(1, -1)
    # the joint score is the sum of the three stage scores, set by set
    for i, j, m in itertools.product(range(n), repeat=3):
        assert joint[0, (i * n + j) * n + m] == pytest.approx(s0[0, i] + s1[0, i, j] + s2[0, i, j, m])
    final = rng.uniform(0.0, 10.0, (1, n**3, 2))
    chosen, scores = top_k_sets(joint, final, k, np.array([radius]))
    want = reference_top_k(joint[0], final[0], k, radius)
    assert list(chosen[0]) == want
    np.testing.assert_allclose(scores[0], joint[0, want])
    if radius == 0.0:  # no suppression: exactly the k highest joint scores of the n^3
        np.testing.assert_allclose(np.sort(scores[0])[::-1], np.sort(joint[0])[::-1][:k])
