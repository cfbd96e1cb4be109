"""Per-type and overall means (NaN-safe), horizon averages and mAP in the aggregator."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from densetnt_rt.metrics import OVERALL, MetricAccumulator, TrajectoryType, evaluate_waymo_sample

LEFT = TrajectoryType.LEFT_TURN


def filled() -> MetricAccumulator:
    acc = MetricAccumulator()
    acc.add("vehicle", {"minADE@3s": 1.0, "MR@3s": 1.0, "minADE@5s": 4.0})
    acc.add("vehicle", {"minADE@3s": 3.0, "MR@3s": float("nan"), "minADE@5s": 4.0})
    acc.add("pedestrian", {"minADE@3s": 0.5, "MR@3s": 0.0, "minADE@5s": float("nan")})
    return acc


def test_means_per_type_skip_nan() -> None:
    table = filled().compute()
    assert table["vehicle"]["minADE@3s"] == pytest.approx(2.0)
    assert table["vehicle"]["MR@3s"] == pytest.approx(1.0)
    assert math.isnan(table["pedestrian"]["minADE@5s"])
    assert filled().counts()["vehicle"]["MR@3s"] == 1


def test_overall_is_the_mean_of_types_or_of_samples() -> None:
    by_type = filled().compute()[OVERALL]
    assert by_type["minADE@3s"] == pytest.approx(1.25)
    assert by_type["MR@3s"] == pytest.approx(0.5)
    assert by_type["minADE@5s"] == pytest.approx(4.0)  # pedestrians have none
    pooled = filled().compute(overall="samples")[OVERALL]
    assert pooled["minADE@3s"] == pytest.approx(1.5)
    assert pooled["MR@3s"] == pytest.approx(0.5)
    with pytest.raises(ValueError, match=re.escape("overall must be one of ('types', 'samples'), got 'median'")):
        filled().compute(overall="median")


def test_horizon_means() -> None:
    table = filled().compute()
    assert table["vehicle"]["minADE"] == pytest.approx(3.0)  # (2.0 + 4.0) / 2
    assert table["pedestrian"]["minADE"] == pytest.approx(0.5)  # the 5 s value is NaN
    assert table[OVERALL]["minADE"] == pytest.approx((1.25 + 4.0) / 2)


def test_map_per_type_and_overall() -> None:
    acc = MetricAccumulator()
    acc.add_map("vehicle", "3s", np.array([0.6, 0.4]), np.array([True, True]), LEFT)
    acc.add_map("vehicle", "3s", np.array([0.5, 0.3]), np.array([False, True]), LEFT)
    acc.add_map("cyclist", "3s", np.array([0.95]), np.array([True]), LEFT)
    table = acc.compute()
    assert table["vehicle"]["mAP@3s"] == pytest.approx(0.75)
    assert table["vehicle"]["soft_mAP@3s"] == pytest.approx(0.5 + 1 / 3)
    assert table["cyclist"]["mAP@3s"] == pytest.approx(1.0)
    assert table[OVERALL]["mAP@3s"] == pytest.approx(0.875)
    assert table[OVERALL]["mAP"] == pytest.approx(0.875)
    # pooled buckets: 0.95 T, 0.6 T, 0.5 F, 0.4 F, 0.3 T over 3 positives
    assert acc.compute(overall="samples")[OVERALL]["mAP@3s"] == pytest.approx(2 / 3 + 0.2)


def test_reserved_type() -> None:
    with pytest.raises(ValueError, match=re.escape("agent type 'all' is reserved for the overall row")):
        MetricAccumulator().add(OVERALL, {"minADE@3s": 1.0})


def test_add_waymo_end_to_end() -> None:
    t = 80
    gt = np.stack([np.arange(1.0, t + 1), np.zeros(t)], axis=-1)
    valid = np.ones(t, bool)
    valid[49] = False
    pred = np.stack([gt + [0.0, 0.5], gt + [0.0, 3.5]])  # the second mode misses at every horizon
    probs = np.array([0.2, 0.8])
    result = evaluate_waymo_sample(pred, probs, gt, valid, np.zeros(t), 12.0)
    acc = MetricAccumulator()
    acc.add_waymo("vehicle", result, probs, TrajectoryType.STRAIGHT)
    row = acc.compute()["vehicle"]
    assert row["minFDE@3s"] == pytest.approx(0.5) and row["MR@3s"] == 0.0
    assert math.isnan(row["minFDE@5s"]) and math.isnan(row["MR@5s"]) and math.isnan(row["mAP@5s"])
    # 3 s: 0.8 F then 0.2 T over one positive -> precision 1/2 at recall 1
    assert row["mAP@3s"] == pytest.approx(0.5)
    assert row["mAP"] == pytest.approx(0.5)
