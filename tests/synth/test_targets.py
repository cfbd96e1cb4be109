"""Targets are chosen like Waymo's tracks_to_predict; a requested target type is always present."""

from __future__ import annotations

import re

import numpy as np
import pytest

from densetnt.synth import SynthConfig, generate_scene
from densetnt.synth.config import TargetConfig


@pytest.mark.parametrize("kind", ["vehicle", "pedestrian", "cyclist"])
def test_requested_target_type_is_present(kind):
    for seed in range(3):
        scene = generate_scene(300 + seed, SynthConfig(), target_type=kind)
        kinds = [scene.track(t).type for t in scene.targets]
        assert kind in kinds
        first = scene.track(scene.targets[0])
        assert first.type == kind and first.valid[10]


def test_unknown_target_type_is_an_error():
    with pytest.raises(
        ValueError, match=re.escape("target_type must be one of ('vehicle', 'pedestrian', 'cyclist'), got 'truck'")
    ):
        generate_scene(1, SynthConfig(), target_type="truck")


def test_targets_move_and_are_mostly_fully_observed(scenes):
    full, moving, total = 0, 0, 0
    for scene in scenes:
        for tid in scene.targets:
            t = scene.track(tid)
            total += 1
            full += t.valid[11:].all()
            xy = t.states[t.valid, :2]
            moving += np.hypot(*(xy[-1] - xy[0])) > 2.0
    # the tracker's range (80-130 m, as far as recorded tracks reach) loses some targets that drive away
    assert 0.6 < full / total < 1.0, "targets are fully observed most of the time, but not always"
    assert moving / total > 0.7


def test_type_weights_steer_the_mix():
    cfg = SynthConfig(targets=TargetConfig(type_weights={"vehicle": 1.0, "pedestrian": 0.0, "cyclist": 0.0}))
    for seed in range(4):
        scene = generate_scene(700 + seed, cfg)
        assert {scene.track(t).type for t in scene.targets} == {"vehicle"}
