"""Waymo AP, mAP and soft mAP against hand-computed precision-recall curves."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from densetnt_rt.metrics import MapAccumulator, TrajectoryType, average_precision, sample_outcomes

LEFT, STRAIGHT = TrajectoryType.LEFT_TURN, TrajectoryType.STRAIGHT


def waymo_reference_ap(conf: np.ndarray, tp: np.ndarray, num_positives: int) -> float:
    """motion_metrics.cc's ComputeMeanAveragePrecision, written as its backward loop."""
    order = sorted(range(len(conf)), key=lambda i: (-conf[i], bool(tp[i])))
    hits, curve = 0, []
    for n, i in enumerate(order, start=1):
        hits += bool(tp[i])
        curve.append((hits / n, hits / num_positives))
    highest, area = curve[-1], 0.0
    for precision, recall in reversed(curve):
        if precision > highest[0]:
            area += highest[0] * (highest[1] - recall)
            highest = (precision, recall)
    return area + highest[1] * highest[0]


def test_ap_of_a_crafted_curve() -> None:
    # precision 1, 1/2, 2/3, 1/2 at recall 1/3, 1/3, 2/3, 2/3 -> 1/3 * 1 + 1/3 * 2/3 = 5/9
    ap = average_precision(np.array([0.9, 0.8, 0.7, 0.6]), np.array([True, False, True, False]), 3)
    assert ap == pytest.approx(5 / 9)


def test_ties_put_false_positives_first() -> None:
    assert average_precision(np.array([0.5, 0.5]), np.array([True, False]), 1) == pytest.approx(0.5)
    assert average_precision(np.array([0.5, 0.4]), np.array([True, False]), 1) == pytest.approx(1.0)


def test_ap_edge_cases() -> None:
    assert average_precision(np.zeros(0), np.zeros(0, bool), 3) == 0.0
    assert average_precision(np.array([0.9, 0.1]), np.array([False, False]), 2) == 0.0
    with pytest.raises(ValueError, match=re.escape("num_positives must be positive, got 0")):
        average_precision(np.array([0.9]), np.array([True]), 0)


def test_ap_matches_waymo_reference_loop() -> None:
    rng = np.random.default_rng(1)
    for _ in range(50):
        n = int(rng.integers(1, 40))
        conf = rng.integers(0, 8, n) / 8.0  # many ties
        tp = rng.random(n) < 0.4
        pos = int(tp.sum()) + int(rng.integers(0, 4))
        if pos == 0:
            continue
        assert average_precision(conf, tp, pos) == pytest.approx(waymo_reference_ap(conf, tp, pos))


def test_sample_outcomes_hard_and_soft() -> None:
    probs, matches = np.array([0.1, 0.5, 0.4]), np.array([True, True, False])
    conf, tp = sample_outcomes(probs, matches)
    assert conf.tolist() == [0.5, 0.4, 0.1] and tp.tolist() == [True, False, False]
    conf, tp = sample_outcomes(probs, matches, soft=True)
    assert conf.tolist() == [0.5, 0.4] and tp.tolist() == [True, False]


def two_sample_bucket(merge: bool = True) -> MapAccumulator:
    acc = MapAccumulator(merge_right_u_turn=merge)
    acc.add(np.array([0.6, 0.4]), np.array([True, True]), LEFT)  # second match: FP (hard) / dropped (soft)
    acc.add(np.array([0.5, 0.3]), np.array([False, True]), LEFT)
    return acc


def test_soft_and_hard_map_differ_on_two_matching_modes() -> None:
    acc = two_sample_bucket()
    # hard: 0.6 T, 0.5 F, 0.4 F, 0.3 T -> 0.5 * 1 + 0.5 * 0.5
    assert acc.mean_average_precision() == pytest.approx(0.75)
    # soft: 0.6 T, 0.5 F, 0.3 T -> 0.5 * 1 + 0.5 * 2/3
    assert acc.mean_average_precision(soft=True) == pytest.approx(0.5 + 1 / 3)
    assert acc.num_samples == 2


def test_map_is_the_mean_over_buckets_with_samples() -> None:
    acc = two_sample_bucket()
    acc.add(np.array([0.9]), np.array([True]), STRAIGHT)
    assert acc.average_precisions() == {LEFT: pytest.approx(0.75), STRAIGHT: pytest.approx(1.0)}
    assert acc.mean_average_precision() == pytest.approx(0.875)


def test_a_sample_without_match_lowers_recall() -> None:
    acc = MapAccumulator()
    acc.add(np.array([0.9]), np.array([True]), STRAIGHT)
    acc.add(np.array([0.8]), np.array([False]), STRAIGHT)
    assert acc.mean_average_precision() == pytest.approx(0.5)


def test_uncounted_samples_and_empty_accumulator() -> None:
    acc = MapAccumulator()
    acc.add(np.array([0.9]), None, STRAIGHT)
    acc.add(np.array([0.9]), np.array([True]), None)
    assert acc.num_samples == 0
    assert math.isnan(acc.mean_average_precision())


def test_right_u_turns_are_binned_with_right_turns() -> None:
    merged = MapAccumulator()
    merged.add(np.array([0.9]), np.array([True]), TrajectoryType.RIGHT_U_TURN)
    assert list(merged.average_precisions()) == [TrajectoryType.RIGHT_TURN]
    apart = MapAccumulator(merge_right_u_turn=False)
    apart.add(np.array([0.9]), np.array([True]), TrajectoryType.RIGHT_U_TURN)
    assert list(apart.average_precisions()) == [TrajectoryType.RIGHT_U_TURN]


def test_merge_pools_samples() -> None:
    a = two_sample_bucket()
    b = MapAccumulator()
    b.add(np.array([0.95]), np.array([True]), LEFT)
    a.merge(b)
    # 0.95 T, 0.6 T, 0.5 F, 0.4 F, 0.3 T over 3 positives -> 1/3 + 1/3 + 1/3 * 3/5
    assert a.mean_average_precision() == pytest.approx(2 / 3 + 0.2)
    assert a.num_samples == 3


def test_soft_map_is_never_below_hard_map() -> None:
    rng = np.random.default_rng(3)
    for _ in range(30):
        acc = MapAccumulator()
        for _ in range(int(rng.integers(1, 12))):
            acc.add(rng.random(6), rng.random(6) < 0.3, LEFT if rng.random() < 0.5 else STRAIGHT)
        hard, soft = acc.mean_average_precision(), acc.mean_average_precision(soft=True)
        assert 0.0 <= hard <= soft + 1e-12 <= 1.0 + 1e-12
