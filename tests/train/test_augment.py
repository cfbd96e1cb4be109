"""Training-time map augmentation: attributes and map elements go as configured, deterministically per scene."""

from __future__ import annotations

import numpy as np

from densetnt.train.augment import AugmentConfig, augment_scene, drop_map_near, strip_map_attributes
from densetnt_rt.scene import Lane, MapData, Polyline, Scene, SignalState, StopSign
from tests.scenes import straight_track


def _scene(scenario_id: str = "a") -> Scene:
    car = straight_track("c", (0.0, 0.0), (10.0, 0.0))  # 91 steps: at x = 10 at the current step, x = 90 at the end
    near_end = Lane("end", np.array([[70.0, 0.0], [110.0, 0.0]]), successors=("start",), is_intersection=True)
    start = Lane("start", np.array([[0.0, 0.0], [30.0, 0.0]]), predecessors=("end",), speed_limit_mps=13.0)
    line = Polyline("l", np.array([[85.0, 2.0], [95.0, 2.0]]))
    m = MapData(lanes=(near_end, start), road_lines=(line,), stop_signs=(StopSign("s", np.zeros(2), ("start",)),))
    return Scene(scenario_id, 0.1, 10, (car,), ("c",), m, signals=(SignalState("end", "stop"),))


def test_strip_map_attributes_keeps_geometry_only():
    out = strip_map_attributes(_scene())
    assert [l.id for l in out.map.lanes] == ["end", "start"]
    assert not any(l.is_intersection or l.successors or l.predecessors or l.speed_limit_mps for l in out.map.lanes)
    assert out.signals == () and out.map.stop_signs[0].lanes == ()
    np.testing.assert_array_equal(out.map.lanes[0].centerline, _scene().map.lanes[0].centerline)


def test_drop_map_near_removes_the_elements_around_the_points_only():
    out = drop_map_near(_scene(), np.array([[90.0, 0.0]]), 15.0)
    assert [l.id for l in out.map.lanes] == ["start"] and out.map.road_lines == () and out.signals == ()


def test_augment_is_off_by_default_and_deterministic_per_scene():
    scene = _scene()
    assert augment_scene(scene, AugmentConfig(), ["c"]) is scene
    always = AugmentConfig(map_attribute_dropout=1.0, map_element_dropout=1.0)
    out = augment_scene(scene, always, ["c"])
    assert [l.id for l in out.map.lanes] == ["start"] and not out.map.lanes[0].predecessors
    half = AugmentConfig(map_attribute_dropout=0.5)
    draws = [bool(augment_scene(_scene(f"s{i}"), half, ["c"]).signals) for i in range(200)]
    assert 60 < sum(draws) < 140  # about half keep their signals
    assert draws == [bool(augment_scene(_scene(f"s{i}"), half, ["c"]).signals) for i in range(200)]
