"""paired_ratio: the ratio of two predictors' mean errors on the same targets, with a scene-bootstrap interval."""

from __future__ import annotations

import numpy as np
import pytest

from densetnt_rt.metrics import paired_ratio


def test_equal_errors_give_one_and_no_verdict() -> None:
    b = np.array([0.5, 1.0, 2.0, 4.0])
    r = paired_ratio(b.copy(), b, np.array(["s0", "s0", "s1", "s2"]))
    assert (r.ratio, r.low, r.high, r.n, r.scenes) == (1.0, 1.0, 1.0, 4, 3)
    assert r.verdict() == "within noise"


def test_a_uniformly_worse_pack_is_worse() -> None:
    b = np.linspace(0.5, 3.0, 12)
    r = paired_ratio(1.1 * b, b, np.arange(12) // 3)
    assert r.ratio == pytest.approx(1.1) and r.low == pytest.approx(1.1) and r.high == pytest.approx(1.1)
    assert r.verdict() == "worse"
    assert paired_ratio(0.9 * b, b, np.arange(12) // 3).verdict() == "better"


def test_one_scenes_miss_is_within_noise() -> None:
    b = np.ones(10)
    a = b.copy()
    a[3] = 5.0  # one far miss in one of ten scenes: the mean is 40 % worse
    r = paired_ratio(a, b, np.arange(10))
    assert r.ratio == pytest.approx(1.4)
    assert r.low == pytest.approx(1.0) and r.high > 1.4  # resamplings without that scene tie
    assert r.verdict() == "within noise"


def test_targets_of_one_scene_are_resampled_together() -> None:
    # 50 targets in scene x are all worse, 50 in scene y equal: two scenes say little, 100 independent targets a lot
    a = np.r_[np.full(50, 2.0), np.ones(50)]
    b = np.ones(100)
    by_scene = paired_ratio(a, b, np.repeat(["x", "y"], 50))
    by_target = paired_ratio(a, b, np.arange(100))
    assert by_scene.ratio == by_target.ratio == pytest.approx(1.5)
    assert by_scene.low == pytest.approx(1.0) and by_scene.high == pytest.approx(2.0)
    assert by_scene.verdict() == "within noise"
    assert 1.3 < by_target.low < 1.5 < by_target.high < 1.7 and by_target.verdict() == "worse"


def test_unscored_targets_are_dropped_from_both() -> None:
    a = np.array([1.0, np.nan, 3.0])
    b = np.array([1.0, np.nan, 1.5])
    r = paired_ratio(a, b, np.array([0, 1, 2]))
    assert (r.n, r.scenes, r.mean_a, r.mean_b) == (2, 2, 2.0, 1.25)
    empty = paired_ratio(np.array([np.nan]), np.array([np.nan]), np.array([0]))
    assert empty.n == 0 and np.isnan(empty.ratio)


def test_deterministic_for_a_seed() -> None:
    rng = np.random.default_rng(3)
    b = rng.gamma(2.0, 1.0, 40)
    a = b * rng.uniform(0.8, 1.3, 40)
    scenes = np.arange(40) // 4
    assert paired_ratio(a, b, scenes, seed=7) == paired_ratio(a, b, scenes, seed=7)
    wide, narrow = paired_ratio(a, b, scenes, level=0.99), paired_ratio(a, b, scenes, level=0.5)
    assert wide.low < narrow.low < narrow.high < wide.high


@pytest.mark.parametrize(
    ("a", "b", "scenes", "match"),
    [
        (np.ones(3), np.ones(2), np.arange(3), "one"),
        (np.ones(3), np.ones(3), np.arange(2), "one"),
        (np.array([1.0, np.nan]), np.ones(2), np.arange(2), "same targets"),
    ],
)
def test_mismatched_inputs_raise(a, b, scenes, match) -> None:
    with pytest.raises(ValueError, match=match):
        paired_ratio(a, b, scenes)
