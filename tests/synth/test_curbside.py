"""Vehicles pull in to parking spots and stop there, parked cars pull out into a gap, and routes that leave or
join the lanes keep the route tables the traffic simulation relies on."""

from __future__ import annotations

import numpy as np

from densetnt.synth import SynthConfig
from densetnt.synth.config import TrafficConfig
from densetnt.synth.roads.geometry import distance_to_polyline
from densetnt.synth.scene.generator import _site
from densetnt.synth.traffic.planning import plan_route
from densetnt.synth.traffic.route import OFF_LANE, ROUTE_DS_M, build_route, join_from, leave_at


def _off_lane_m(scene, xy: np.ndarray) -> np.ndarray:
    """(P,) how far each point lies beyond the nearest vehicle lane's half width."""
    lanes = [ln for ln in scene.map.lanes if ln.type == "vehicle"]
    return np.min([distance_to_polyline(xy, ln.centerline) - ln.width_m / 2 for ln in lanes], axis=0)


def test_some_vehicles_pull_in_and_stop_off_the_lanes_and_some_pull_out(scenes):
    pulled_in, pulled_out = 0, 0
    for scene in scenes:
        for t in scene.tracks:
            if t.type != "vehicle":
                continue
            st = t.states[t.valid]
            speed = np.hypot(*st[:, 3:5].T)
            moved = np.hypot(*(st[-1, :2] - st[0, :2]))
            off = _off_lane_m(scene, st[[0, -1], :2])
            if moved > 5.0 and speed[-1] < 0.3 and off[1] > 0.5:
                pulled_in += 1
                assert np.all(np.diff(speed[-5:]) <= 0.05), "comes to rest smoothly"
            if moved > 5.0 and speed[0] < 0.1 and off[0] > 0.5:
                pulled_out += 1
                assert speed.max() < 20.0
    assert pulled_in >= 1 and pulled_out >= 1, (pulled_in, pulled_out)


def _a_route():
    def lanes(seed):  # a road's first lane, long enough for a 120 m route
        site = _site(seed, SynthConfig())
        return site, [ln for ln in site.world.net.lanes if ln.road >= 0 and ln.slot == 0 and ln.length_m > 60]

    site, found = next((s, f) for s, f in map(lanes, range(3, 40)) if f)
    rng = np.random.default_rng(0)
    lane = found[0]
    raw = plan_route(site.ix, rng, lane.index, 5.0, 120.0, TrafficConfig())
    return build_route(site.ix, raw, rng, TrafficConfig().lateral, 1.0)


def test_leaving_the_lanes_keeps_the_route_up_to_the_turn_and_forgets_the_lanes_after_it():
    route = _a_route()
    k = 60
    right = np.array([np.sin(route.heading[k]), -np.cos(route.heading[k])])
    curve = route.xy[k] + np.linspace(0, 1, 40)[:, None] * (
        12.0 * np.array([np.cos(route.heading[k]), np.sin(route.heading[k])]) + 4.0 * right
    )
    out = leave_at(route, k, curve, 4.0)
    np.testing.assert_array_equal(out.xy[: k + 1], route.xy[: k + 1])
    step = np.hypot(*np.diff(out.xy[k:], axis=0).T)
    np.testing.assert_allclose(step, ROUTE_DS_M, atol=1e-6)
    assert np.all(out.lane[k + 1 :] == OFF_LANE) and np.all(out.limit_mps[k + 1 :] == 4.0)
    assert abs(out.heading[k + 1] - out.heading[k]) < 0.5, "headings continue (unwrapped)"
    assert all(lo <= k * ROUTE_DS_M for _, lo, _ in out.table.values())
    assert all(s <= k * ROUTE_DS_M for s, _ in out.gates)


def test_joining_the_lanes_moves_the_route_tables_along_by_the_curve():
    route = _a_route()
    start = (
        route.xy[0]
        + np.array([np.sin(route.heading[0]), -np.cos(route.heading[0])]) * 3.0
        - 10.0 * np.array([np.cos(route.heading[0]), np.sin(route.heading[0])])
    )
    curve = np.linspace(start, route.xy[0], 50)
    out = join_from(route, curve, 3.5, float(route.lane_s[0]) - 10.0)
    n = len(out.xy) - len(route.xy)
    assert n == round(np.hypot(*(route.xy[0] - start)) / ROUTE_DS_M)
    np.testing.assert_array_equal(out.xy[n:], route.xy)
    first = int(route.lane[0])
    for ln, (off, lo, hi) in route.table.items():
        o2, lo2, hi2 = out.table[ln]
        assert o2 == off + n * ROUTE_DS_M and hi2 == hi + n * ROUTE_DS_M
        assert lo2 == (0.0 if ln == first else lo + n * ROUTE_DS_M)
    assert [g[0] for g in out.gates] == [g[0] + n * ROUTE_DS_M for g in route.gates]
    assert np.all(out.lane[:n] == first) and np.all(np.diff(out.lane_s[: n + 1]) > 0)
