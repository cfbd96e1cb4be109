"""Training-time goal subsampling keeps the labels (nearest candidates to the true goals) and is deterministic."""

from __future__ import annotations

import numpy as np

from densetnt.train.samples import NEAR_GOALS, Sample, subsample_goals


def _sample(n_goals: int = 2000) -> Sample:
    rng = np.random.default_rng(0)
    goals = rng.uniform(-50, 50, (n_goals, 2)).astype(np.float32)
    true = np.array([[1.3, 20.2], [2.1, 35.7], [-3.3, 48.9]], dtype=np.float32)
    return Sample(
        np.zeros((1, 10, 30), np.float32),
        np.ones((1, 10), bool),
        np.zeros((1, 4), np.float32),
        goals,
        np.zeros((80, 2), np.float32),
        np.ones(80, bool),
        true,
        np.ones(3, bool),
    )


def test_labels_survive_and_size_is_capped():
    s = _sample()
    sub = subsample_goals(s, 256, seed=7)
    assert len(sub.goals) == 256
    for g in s.true_goals:
        full = s.goals[np.argmin(np.linalg.norm(s.goals - g, axis=1))]
        kept = sub.goals[np.argmin(np.linalg.norm(sub.goals - g, axis=1))]
        np.testing.assert_array_equal(full, kept)
    # the hard negatives around each true goal are all there
    for g in s.true_goals:
        nearest = s.goals[np.argsort(np.linalg.norm(s.goals - g, axis=1))[: NEAR_GOALS + 1]]
        assert {tuple(x) for x in nearest} <= {tuple(x) for x in sub.goals}


def test_deterministic_per_seed_and_noop_when_small():
    s = _sample()
    a, b, c = subsample_goals(s, 256, 1), subsample_goals(s, 256, 1), subsample_goals(s, 256, 2)
    np.testing.assert_array_equal(a.goals, b.goals)
    assert not np.array_equal(a.goals, c.goals)
    assert subsample_goals(s, 0, 1) is s and subsample_goals(s, 5000, 1) is s
