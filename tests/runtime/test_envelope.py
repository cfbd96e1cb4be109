"""Kinematic envelope of goal candidates and the speed-sized submap: what a target can reach is a candidate
whatever the map says, what it cannot reach is not, and a fast car's submap reaches its 8 s endpoint."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from densetnt_rt.goals import GoalConfig, sample_goals
from densetnt_rt.goals.envelope import arc_length_and_curvature, envelope_cells, max_travel_m
from densetnt_rt.scene import Lane, MapData, Scene
from densetnt_rt.vectorise import VectoriserConfig, in_submap, prepare_scene, target_frame, vectorise_targets
from tests.scenes import straight_track

ENVELOPE = GoalConfig.for_agent_type("vehicle", envelope_horizon_s=8.0)


def _lone_car(speed_mps: float, lanes=()) -> Scene:
    """A car driving along +x at ``speed_mps`` from the origin (current index 10), the map holding ``lanes``."""
    car = straight_track("c", (-10 * 0.1 * speed_mps, 0.0), (speed_mps, 0.0))
    return Scene("e", 0.1, 10, (car,), ("c",), MapData(lanes=tuple(lanes)))


def _closest_m(points: np.ndarray, xy) -> float:
    return float(np.linalg.norm(points - np.asarray(xy, dtype=np.float64), axis=1).min())


def test_arc_length_and_curvature_of_hand_points():
    # straight ahead: s = y, kappa = 0; a quarter circle of radius 10 to (10, 10): s = 5 pi, kappa = 1/10
    s, k = arc_length_and_curvature(np.array([[0.0, 7.0], [10.0, 10.0], [-10.0, 10.0], [0.0, -3.0]]))
    np.testing.assert_allclose(s[:3], [7.0, 5 * np.pi, 5 * np.pi])
    np.testing.assert_allclose(k[:3], [0.0, 0.1, -0.1])
    assert np.isinf(s[3])  # straight behind is not reachable forward


@pytest.mark.parametrize("speed_mps", [0.0, 4.0, 12.0, 25.0])
def test_envelope_holds_reachable_points_and_not_unreachable_ones(speed_mps):
    cells = envelope_cells(speed_mps, ENVELOPE) * ENVELOPE.spacing_m
    s_max = max_travel_m(speed_mps, ENVELOPE)
    # driving on at constant speed for 3, 5 and 8 s, and a gentle curve, are always covered within 2 m
    for t in (3.0, 5.0, 8.0):
        assert _closest_m(cells, (0.0, speed_mps * t)) <= 1.5
    r = max(60.0, 1.0 / (ENVELOPE.envelope_lat_accel_mps2 / max(speed_mps, 1e-3) ** 2))
    a = min(0.5 * s_max / r, np.pi / 2)
    assert _closest_m(cells, (r * (1 - np.cos(a)), r * np.sin(a))) <= 1.5
    # beyond the longest travel and straight behind are not candidates
    ahead = np.linalg.norm(cells, axis=1)
    assert ahead.max() <= s_max + ENVELOPE.envelope_margin_m + ENVELOPE.envelope_margin_per_m * s_max + 2.0
    assert _closest_m(cells, (0.0, -30.0)) > 3.0


def test_a_car_off_the_map_gets_candidates_along_its_way():
    # the only lane is far to the side: without the envelope the 5 s position at 10 m/s has no candidate
    lane = Lane("side", np.array([[-50.0, 60.0], [100.0, 60.0]]), width_m=3.5)
    scene = _lone_car(10.0, [lane])
    prepared = prepare_scene(scene, VectoriserConfig())
    frame = target_frame(prepared, "c")
    true_local = frame.to_local(np.array([50.0, 0.0]))
    without = sample_goals(prepared, ["c"], GoalConfig.for_agent_type("vehicle")).row(0)
    with_env = sample_goals(prepared, ["c"], ENVELOPE)
    assert _closest_m(without, true_local) > 10.0
    assert _closest_m(with_env.row(0), true_local) <= 1.5
    assert not with_env.fallback[0]


def test_the_submap_of_a_fast_car_reaches_its_8s_endpoint():
    lane = Lane("road", np.array([[-100.0, 0.0], [400.0, 0.0]]), width_m=3.7)
    scene = _lone_car(30.0, [lane])
    fixed, capsule = VectoriserConfig(), VectoriserConfig(submap_horizon_s=8.0)
    end = np.array([240.0, 0.0])  # 8 s at 30 m/s
    for cfg, inside in ((fixed, False), (capsule, True)):
        prepared = prepare_scene(scene, cfg)
        frame = target_frame(prepared, "c")
        assert bool(in_submap(frame.to_local(end), cfg, frame.submap_extra_m)) is inside
        goals = sample_goals(prepared, ["c"], GoalConfig.for_agent_type("vehicle")).row(0)
        assert (_closest_m(goals, frame.to_local(end)) <= 1.0) is inside
    # a slow car keeps the paper's circle
    assert VectoriserConfig(submap_horizon_s=8.0).submap_extra_m(5.0) == 0.0
    # the capsule's map segments all lie in its region; the circle's are a subset
    rows = [vectorise_targets(prepare_scene(scene, c), ["c"]).row(0).polyline_mask.sum() for c in (fixed, capsule)]
    assert rows[1] > rows[0]


def test_envelope_config_is_checked():
    with pytest.raises(Exception, match="multiple"):
        replace(ENVELOPE, envelope_spacing_m=1.5)


@pytest.mark.parametrize("speed_mps", [0.0, 4.0, 12.0, 25.0])
@pytest.mark.parametrize("box_m", [(-80.0, 80.0, -50.0, 110.0), (-3.1, 7.0, 0.0, 33.3), (40.0, 45.0, 0.0, 10.0)])
def test_an_envelope_laid_out_in_a_box_is_the_full_envelope_cut_to_it(speed_mps, box_m):
    full = envelope_cells(speed_mps, ENVELOPE)
    pts = full * ENVELOPE.spacing_m
    x0, x1, y0, y1 = box_m
    within = (pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1)
    np.testing.assert_array_equal(envelope_cells(speed_mps, ENVELOPE, box_m), full[within])  # same cells, same order
