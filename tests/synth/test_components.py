"""Hand-checked cases for the building blocks: geometry, IDM, signal plans, cropping, the traffic sim."""

from __future__ import annotations

import numpy as np

from densetnt.synth.config import MapConfig, TrafficConfig
from densetnt.synth.roads.geometry import distance_to_polyline, headings, hermite
from densetnt.synth.roads.world import build_world
from densetnt.synth.scene.crop import MapCropper
from densetnt.synth.traffic import idm
from densetnt.synth.traffic.packing import braking_envelope
from densetnt.synth.traffic.planning import index_roads, plan_route
from densetnt.synth.traffic.route import build_route
from densetnt.synth.traffic.signals import (
    ALL_RED,
    AMBER_PHASE,
    CAUTION,
    GO,
    GREEN,
    PERMISSIVE,
    STOP,
    SignalPlan,
    lane_codes,
)
from densetnt.synth.traffic.simulation import Drivers, TrafficSim, lane_facts
from densetnt_rt.scene import Lane, MapData


def test_hermite_quarter_turn_hits_both_ends_with_the_right_headings():
    pts = hermite(np.zeros(2), 0.0, np.array([10.0, 10.0]), np.pi / 2, 50)
    assert np.allclose(pts[0], 0) and np.allclose(pts[-1], [10, 10])
    h = headings(pts)
    assert abs(h[0]) < 0.05 and abs(h[-1] - np.pi / 2) < 0.05
    r = np.hypot(pts[:, 0] - 0.0, pts[:, 1] - 10.0)  # a circle of radius 10 about (0, 10)
    assert np.abs(r - 10.0).max() < 0.3


def test_distance_to_polyline():
    a = np.array([[0.0, 0.0], [10.0, 0.0]])
    assert np.allclose(distance_to_polyline(np.array([[5.0, 2.0], [-3.0, 4.0]]), a), [2.0, 5.0])


def test_idm_free_road_and_closing_in():
    one = np.ones(1)
    v0 = 10.0 * one
    assert np.isclose(idm.free_accel(0 * one, v0, 1.5 * one, 2 * one), 1.5)
    assert np.isclose(idm.free_accel(v0, v0, 1.5 * one, 2 * one), 0.0)
    params = (1.5 * one, 2 * one, 1.5 * one, 2 * one)
    far = idm.accel(0 * one, v0, np.full(1, np.inf), 0 * one, 0 * one, *params, 7.0)
    assert np.isclose(far, 1.5)
    close = idm.accel(v0, v0, 5.0 * one, 0 * one, 0 * one, *params, 7.0)
    assert close < -2.0, "approaching a standing car 5 m ahead at 10 m/s brakes hard"
    cut_in = idm.accel(v0, v0, 5.0 * one, 10.0 * one, 0 * one, *params, 7.0)
    plain_idm = idm.free_accel(v0, v0, 1.5 * one, 2 * one) - 1.5 * (idm.desired_gap(v0, 0 * one, *params) / 5.0) ** 2
    assert plain_idm < cut_in < 0.0, "a close leader at our speed: brake, but less than plain IDM would"
    assert np.isclose(idm.cah(v0, 12 * one, 0 * one, 5 * one, 1.5 * one), 0.0), "faster leader: no braking needed"


def test_braking_envelope_reaches_a_lower_cap_at_the_given_deceleration():
    cap = np.full((1, 201), 15.0)
    cap[0, 100:] = 5.0  # 50 m ahead (0.5 m samples)
    env = braking_envelope(cap, np.array([2.0]))
    assert np.isclose(env[0, 100], 5.0) and np.isclose(env[0, 0], min(15.0, np.sqrt(25 + 2 * 2.0 * 50)))
    assert np.all(np.diff(env[0, :100]) <= 1e-9)


def test_signal_plan_cycles_through_green_amber_red():
    plan = SignalPlan(
        (
            (20.0, GREEN, 0),
            (4.0, AMBER_PHASE, 0),
            (2.0, ALL_RED, 0),
            (20.0, GREEN, 1),
            (4.0, AMBER_PHASE, 1),
            (2.0, ALL_RED, 1),
        ),
        offset_s=0.0,
        arrows=False,
    )
    phases = plan.phases_at(np.array([1.0, 21.0, 25.0, 30.0]))
    assert phases.tolist() == [0, 1, 2, 3]
    assert plan.state(0, 0, "straight") == GO and plan.state(0, 0, "left") == PERMISSIVE
    assert plan.state(1, 0, "straight") == CAUTION and plan.state(3, 0, "straight") == STOP


def test_cropper_drops_far_features_and_dangling_links():
    near = Lane("a", np.array([[0.0, 0.0], [10.0, 0.0]]), successors=("b",))
    far = Lane("b", np.array([[500.0, 0.0], [510.0, 0.0]]), predecessors=("a",))
    out = MapCropper(MapData(lanes=(near, far)))(np.zeros(2), 50.0)
    assert [ln.id for ln in out.lanes] == ["a"] and out.lanes[0].successors == ()


def _signal_world():
    for seed in range(40):
        world = build_world(np.random.default_rng(seed), MapConfig(layout_weights={"cross": 1.0}))
        if world.controls[0] == "signal":
            return world
    raise AssertionError("no signalised cross junction in 40 seeds")


def _one_car_run(go: bool) -> tuple[float, float, float]:
    """A car starting >= 60 m before a signalised junction at 8 m/s; the light stays red (or green) for 20 s.
    Returns the route position of the stop line, the car's final position (centre) and speed."""
    world = _signal_world()
    ix, net = index_roads(world.net), world.net
    lane = next(
        ln
        for ln in net.lanes
        if ln.road >= 0
        and ln.slot >= 0
        and any(net.lanes[c].turn == "straight" and net.lanes[c].signal_group >= 0 for c in ln.successors)
    )
    upstream = lane.length_m
    while upstream < 60.0 and lane.predecessors:
        lane = net.lanes[lane.predecessors[0]]
        upstream += lane.length_m
    cfg = TrafficConfig(turn_weights={"straight": 1.0}, p_lane_change=0.0)
    raw = plan_route(ix, np.random.default_rng(0), lane.index, 0.0, 300.0, cfg)
    route = build_route(ix, raw, np.random.default_rng(1), cfg.lateral, 0.0)
    times = np.arange(200) * 0.1
    codes = lane_codes(net, times)
    codes[:, :] = GO if go else STOP
    one = np.ones(1)
    drivers = Drivers(
        v_factor=one,
        accel=1.5 * one,
        decel=2.0 * one,
        headway=1.5 * one,
        min_gap=2.0 * one,
        lat_accel=2.5 * one,
        length=4.5 * one,
        wait_s=one,
        rolling=np.zeros(1, bool),
        gap_s=4.0 * one,
        noise=0 * one,
        invisible_to_cars=np.zeros(1, bool),
        is_car=np.ones(1, bool),
        brake_start=one,
    )
    sim = TrafficSim(
        [route],
        drivers,
        lane_facts(net, world.conflicts, set()),
        np.zeros(1),
        8.0 * one,
        codes,
        np.zeros((200, 0), bool),
        np.zeros(0, np.int64),
        np.zeros(0),
        np.random.default_rng(2),
        0.1,
        7.0,
    )
    s, v, _ = sim.run(times)
    assert route.gates and route.gates[0][0] > 50.0
    return float(route.gates[0][0]), float(s[-1, 0]), float(v[-1, 0])


def test_a_car_stops_at_a_red_light_and_passes_a_green_one():
    gate, s_end, v_end = _one_car_run(go=False)
    assert s_end + 2.25 < gate and s_end + 2.25 > gate - 4.0 and v_end < 0.1
    gate, s_end, v_end = _one_car_run(go=True)
    assert s_end > gate + 20.0 and v_end > 3.0
