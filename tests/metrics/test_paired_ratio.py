"""paired_ratio: the ratio of two predictors' mean errors on the same targets, with a scene-bootstrap interval."""

from __future__ import annotations

import numpy as np
import pytest

from densetnt_rt.metrics import paired_ratio


def test_equal_errors_give_one_and_no_verdict() -> None:
    b = np.linspace(0.5, 4.0, 10)
    r = paired_ratio(b.copy(), b, np.array(["s0", "s0", *(f"s{i}" for i in range(1, 9))]))
    assert (r.ratio, r.low, r.high, r.n, r.scenes) == (1.0, 1.0, 1.0, 10, 9)
    assert r.verdict() == "within noise"


def test_a_few_scenes_give_no_verdict() -> None:
    b = np.linspace(0.5, 3.0, 30)
    r = paired_ratio(2.0 * b, b, np.arange(30) // 10)  # 30 targets, all twice as far off, in 3 scenes
    assert r.ratio == pytest.approx(2.0) and r.low == pytest.approx(2.0)
    assert r.verdict() == "too few scenes (3)"


def test_a_uniformly_worse_pack_is_worse() -> None:
    b = np.linspace(0.5, 3.0, 12)
    r = paired_ratio(1.1 * b, b, np.arange(12) // 1.5)
    assert r.ratio == pytest.approx(1.1) and r.low == pytest.approx(1.1) and r.high == pytest.approx(1.1)
    assert r.verdict() == "worse"
    assert paired_ratio(0.9 * b, b, np.arange(12) // 1.5).verdict() == "better"


def test_one_scenes_miss_is_within_noise() -> None:
    b = np.ones(10)
    a = b.copy()
    a[3] = 5.0  # one far miss in one of ten scenes: the mean is 40 % worse
    r = paired_ratio(a, b, np.arange(10))
    assert r.ratio == pytest.approx(1.4)
    assert r.low == pytest.approx(1.0) and r.high > 1.4  # resamplings without that scene tie
    assert r.verdict() == "within noise"


def test_targets_of_one_scene_are_resampled_together() -> None:
    # 10 targets in each of 10 scenes; in 3 scenes all are twice as far off: 10 draws, not 100
    a = np.r_[np.full(30, 2.0), np.ones(70)]
    b = np.ones(100)
    by_scene = paired_ratio(a, b, np.arange(100) // 10)
    by_target = paired_ratio(a, b, np.arange(100))
    assert by_scene.ratio == by_target.ratio == pytest.approx(1.3)
    assert by_scene.high - by_scene.low > 2.5 * (by_target.high - by_target.low)
    assert by_scene.low <= 1.05 and by_scene.verdict() == "within noise"
    assert 1.15 < by_target.low < 1.3 < by_target.high < 1.45 and by_target.verdict() == "worse"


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
