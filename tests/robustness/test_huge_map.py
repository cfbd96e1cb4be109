"""A gigantic map (20,000 lanes over 10 km) vectorises and gets goal candidates: only the map near the targets
is resampled, so the work and memory do not grow with the lanes far away."""

from __future__ import annotations

import numpy as np

from densetnt_rt.goals import GoalConfig, sample_goals
from densetnt_rt.scene import Lane, MapData, Scene
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene, vectorise_targets
from tests.scenes import straight_track


def test_twenty_thousand_lanes():
    rng = np.random.default_rng(0)
    starts = rng.uniform(-5000, 5000, (20000, 2))
    angle = rng.uniform(-np.pi, np.pi, 20000)
    ends = starts + 60.0 * np.stack([np.cos(angle), np.sin(angle)], 1)
    lanes = tuple(Lane(str(i), np.stack([a, b])) for i, (a, b) in enumerate(zip(starts, ends)))
    lanes += (Lane("through", np.array([[-20000.0, 0.0], [20000.0, 0.0]])),)  # 40 km long, one segment
    target = straight_track("t", (0.0, 0.0), (10.0, 0.0))
    scene = Scene("huge", 0.1, 10, (target,), ("t",), MapData(lanes=lanes))
    prepared = prepare_scene(scene, VectoriserConfig())
    assert len(prepared.lane_points) < 20000  # near the target only, not 40 km of the long lane
    batch = vectorise_targets(prepared, ["t"])
    goals = sample_goals(prepared, ["t"], GoalConfig())
    assert np.isfinite(batch.vectors).all() and goals.mask.sum() > 500
    # the long lane is present around the target, resampled at ~1 m
    on_axis = goals.row(0)[np.abs(goals.row(0)[:, 0]) < 0.5]
    assert on_axis[:, 1].min() <= -49.0 and on_axis[:, 1].max() >= 109.0
