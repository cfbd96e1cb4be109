"""Road networks look like real maps: linked lane segments, realistic widths, junction lanes, features."""

from __future__ import annotations

import numpy as np
import pytest

from densetnt.synth.config import LAYOUTS, MapConfig
from densetnt.synth.roads.world import build_world


def test_every_link_exists_and_successors_continue_the_lane(scenes):
    for scene in scenes:
        lanes = {ln.id: ln for ln in scene.map.lanes}
        for ln in lanes.values():
            for sid in ln.successors:
                assert sid in lanes, f"{scene.scenario_id}: successor {sid} of {ln.id} missing"
                gap = np.hypot(*(lanes[sid].centerline[0] - ln.centerline[-1]))
                assert gap < 0.5, f"{scene.scenario_id}: lane {ln.id} -> {sid} gap {gap:.2f} m"
                assert ln.id in lanes[sid].predecessors
            for nid in ln.left_neighbors + ln.right_neighbors:
                assert nid in lanes


def test_lane_widths_lengths_and_speed_limits(scenes):
    widths, lengths = [], []
    for scene in scenes:
        for ln in scene.map.lanes:
            assert ln.width_m is not None and ln.speed_limit_mps is not None
            length = np.hypot(*np.diff(ln.centerline, axis=0).T).sum()
            lengths.append(length)
            if ln.type == "vehicle" and not ln.is_intersection:
                widths.append(ln.width_m)
    widths = np.array(widths)
    assert widths.min() >= 3.0 - 1e-6 and widths.max() <= 3.9 + 1e-6
    assert 4.0 <= np.median(lengths) <= 60.0, "lane segments are ~10-60 m like real lane segments"


def test_neighbours_are_side_by_side_and_same_direction(scenes):
    for scene in scenes[:6]:
        lanes = {ln.id: ln for ln in scene.map.lanes}
        for ln in lanes.values():
            for nid in ln.left_neighbors + ln.right_neighbors:
                other = lanes[nid]
                mid = ln.centerline[len(ln.centerline) // 2]
                d = np.hypot(*(other.centerline - mid).T).min()
                assert 1.5 < d < 6.0
                h1 = np.arctan2(*(ln.centerline[-1] - ln.centerline[0])[::-1])
                h2 = np.arctan2(*(other.centerline[-1] - other.centerline[0])[::-1])
                assert abs(np.angle(np.exp(1j * (h1 - h2)))) < 0.5


@pytest.mark.parametrize("layout", [x for x in LAYOUTS if x != "bend"])
def test_every_junction_layout_builds_connected_junction_lanes(layout):
    cfg = MapConfig(layout_weights={layout: 1.0})
    world = build_world(np.random.default_rng(11), cfg)
    junction = [ln for ln in world.net.lanes if ln.is_intersection]
    assert len(junction) >= 6
    for ln in junction:
        assert ln.predecessors and ln.successors
    turns = {ln.turn for ln in junction}
    if layout == "roundabout":
        assert {"entry", "exit"} <= turns
    else:
        assert {"straight", "left", "right"} <= turns
    m = world.net.to_map_data()
    assert m.road_edges and m.road_lines
    if layout != "roundabout":
        assert world.controls[0] in ("signal", "all_stop", "minor_stop", "none")


def test_map_features_of_real_maps_are_present(scenes):
    kinds = {"crosswalks": 0, "driveways": 0, "stop_signs": 0, "bike": 0, "signals": 0}
    line_types = set()
    for s in scenes:
        kinds["crosswalks"] += len(s.map.crosswalks)
        kinds["driveways"] += len(s.map.driveways)
        kinds["stop_signs"] += len(s.map.stop_signs)
        kinds["bike"] += sum(ln.type == "bike" for ln in s.map.lanes)
        kinds["signals"] += len(s.signals)
        line_types |= {x.type for x in s.map.road_lines}
    assert all(v > 0 for v in kinds.values()), kinds
    assert {"broken_single_white", "solid_double_yellow"} <= line_types
