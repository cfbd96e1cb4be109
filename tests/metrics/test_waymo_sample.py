"""evaluate_waymo_sample: keys, horizons, NaN for invalid steps, overlap keys."""

from __future__ import annotations

import math

import numpy as np
import pytest

from densetnt_rt.metrics import AgentBoxes, TargetBox, evaluate_waymo_sample

T = 80


def straight() -> tuple[np.ndarray, np.ndarray]:
    gt = np.stack([np.arange(1.0, T + 1), np.zeros(T)], axis=-1)
    return gt, np.stack([gt + [0.0, 1.5], gt + [0.0, 3.5]])


def test_values_per_horizon() -> None:
    gt, pred = straight()
    valid = np.ones(T, bool)
    valid[49] = False
    r = evaluate_waymo_sample(pred, np.array([0.6, 0.4]), gt, valid, np.zeros(T), 12.0)
    assert sorted(r.values) == sorted(f"{m}@{h}" for m in ("minADE", "minFDE", "MR") for h in ("3s", "5s", "8s"))
    assert r.values["minFDE@3s"] == pytest.approx(1.5)
    assert r.values["MR@3s"] == 1.0  # 1.5 m lateral > 1.0 m
    assert math.isnan(r.values["MR@5s"]) and math.isnan(r.values["minFDE@5s"])
    assert r.values["minADE@5s"] == pytest.approx(1.5)
    assert r.values["MR@8s"] == 0.0  # 1.5 m <= 3.0 m
    assert r.matches["5s"] is None
    assert r.matches["8s"].tolist() == [True, False]


def test_overlap_keys_when_boxes_are_given() -> None:
    gt, pred = straight()
    other = AgentBoxes(
        xy=np.tile([[[40.0, 4.0]]], (1, T, 1)),  # in the way of the 3.5 m mode only
        heading=np.zeros((1, T)),
        length_m=np.array([4.0]),
        width_m=np.array([2.0]),
        valid=np.ones((1, T), bool),
    )
    target = TargetBox(4.0, 2.0, np.zeros(2), 0.0)
    r = evaluate_waymo_sample(
        pred, np.array([0.4, 0.6]), gt, np.ones(T, bool), np.zeros(T), 12.0, target=target, others=other
    )
    assert (r.values["OR@3s"], r.values["OR@5s"], r.values["OR@8s"]) == (0.0, 1.0, 1.0)  # first overlaps at step 36
