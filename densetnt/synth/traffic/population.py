"""The agents of one scene and their true motion: walkers, lane-following vehicles and cyclists, parked cars."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt.synth.config import SynthConfig
from densetnt.synth.roads.conflicts import segment_crossing
from densetnt.synth.roads.network import Crossing
from densetnt.synth.roads.world import World
from densetnt.synth.tracker.observe import Truth
from densetnt.synth.traffic.agents import ParkedCar, sample_drivers, spawn_cyclists, spawn_vehicles, spawn_walkers
from densetnt.synth.traffic.clock import Clock
from densetnt.synth.traffic.curbside import pull_in, pull_out
from densetnt.synth.traffic.pedestrians import WalkPlan, crossing_allowed, simulate_walkers
from densetnt.synth.traffic.planning import RouteIndex, plan_route
from densetnt.synth.traffic.route import ROUTE_DS_M, Route, build_route
from densetnt.synth.traffic.signals import closed_for_s, open_for_s
from densetnt.synth.traffic.simulation import (
    G_GREEN,
    G_OPEN,
    G_RED,
    G_STOP,
    STOP_MARGIN_M,
    TrafficSim,
    _gate_kinds,
    lane_facts,
)

SPAWN_RADIUS_M = 140.0
KEEP_RADIUS_M = 75.0
BLOCK_RADIUS_M = 3.5
START_DECEL_MPS2 = 1.2  # vehicles start no faster than lets them stop comfortably at a closed entry ahead
DISCHARGE_S = 30.0  # a queue left from the last red may still be pulling away this long into the green
START_UP_S = 1.3  # each driver of a queue pulling away starts this long after the one ahead
DEPART_BY_S = 6.0  # parked cars that pull out leave before this recorded time (the future shows them going)


@dataclass
class Walkers:
    """Everyone on foot (and sidewalk cyclists): positions (T_all, P, 2), recorded truths, and the places
    where they cross lanes (crosswalks of the map plus this scene's jaywalks)."""

    xy: np.ndarray
    truths: list[Truth]
    crossings: list[Crossing]


def walker_truths(
    world: World,
    ix: RouteIndex,
    rng: np.random.Generator,
    cfg: SynthConfig,
    focus: np.ndarray,
    clock: Clock,
    target_type: str | None,
) -> Walkers:
    p, c = cfg.pedestrians, cfg.cyclists
    duration = float(clock.sim[-1] - clock.sim[0])
    count = int(rng.integers(p.count[0], p.count[1] + 1))
    plans = spawn_walkers(ix, rng, p, focus, 90.0, count, duration)
    plans += spawn_walkers(ix, rng, p, focus, 35.0, _boost(cfg, target_type, "pedestrian"), duration)
    n_side = int(rng.binomial(c.count[1], c.p_sidewalk / 2))
    plans += spawn_walkers(ix, rng, p, focus, 80.0, n_side, duration, "cyclist", (2.0, 4.5))
    allowed = crossing_allowed(world.net.signal_plans, clock.sim)
    xy, head, speed = simulate_walkers(plans, clock.sim, allowed, rng, p.wander_m)
    vel = clock.resample(np.gradient(xy, clock.sim, axis=0)) if len(plans) else np.zeros((len(clock.rec), 0, 2))
    xy_rec, head_rec, speed_rec = clock.resample(xy), clock.resample(head), clock.resample(speed)
    truths = []
    for i, plan in enumerate(plans):
        h = _hold_heading(head_rec[:, i], speed_rec[:, i], rng, plan.standing)
        size = (
            (rng.uniform(0.45, 0.95), rng.uniform(0.45, 0.95))
            if plan.kind == "pedestrian"
            else (rng.uniform(1.55, 2.0), rng.uniform(0.55, 0.85))
        )
        truths.append(
            Truth(
                "",
                plan.kind,
                float(size[0]),
                float(size[1]),
                xy_rec[:, i],
                h,
                vel[:, i],
                np.ones(len(clock.rec), dtype=bool),
            )
        )
    return Walkers(xy, truths, list(world.net.crossings) + _jaywalk_crossings(world, plans))


def _boost(cfg: SynthConfig, target_type: str | None, kind: str) -> int:
    return cfg.targets.boost_count if target_type == kind else 0


def _jaywalk_crossings(world: World, plans: list[WalkPlan]) -> list[Crossing]:
    out = []
    for plan in plans:
        if plan.jaywalk is None:
            continue
        a, b, road = plan.jaywalk
        for lane in world.net.lanes:
            if lane.road == road:
                hit = segment_crossing(lane.centerline, lane.s_cum, a, b)
                if hit is not None:
                    out.append(Crossing(lane.index, hit[0], hit[1], -1))
    return out


def _hold_heading(head: np.ndarray, speed: np.ndarray, rng: np.random.Generator, standing: bool) -> np.ndarray:
    """Heading of the motion while moving, the last one while still; a random one for standing people."""
    if standing:
        return np.full(len(head), float(rng.uniform(-np.pi, np.pi)))
    idx = np.maximum.accumulate(np.where(speed > 0.15, np.arange(len(head)), 0))
    return head[idx]


def crossing_blocked(walkers: Walkers) -> np.ndarray:
    """(T_all, C) bool: a walker within BLOCK_RADIUS_M of crossing point c (on it or about to step on)."""
    cr, xy = walkers.crossings, walkers.xy
    if not cr or xy.shape[1] == 0:
        return np.zeros((xy.shape[0], len(cr)), dtype=bool)
    pts = np.array([c.point for c in cr])  # (C, 2)
    d2 = (xy[:, None, :, 0] - pts[None, :, None, 0]) ** 2 + (xy[:, None, :, 1] - pts[None, :, None, 1]) ** 2
    return (d2 < BLOCK_RADIUS_M**2).any(axis=2)


def mover_truths(
    world: World,
    ix: RouteIndex,
    rng: np.random.Generator,
    cfg: SynthConfig,
    focus: np.ndarray,
    clock: Clock,
    codes: np.ndarray,
    walkers: Walkers,
    target_type: str | None,
    parked: list[ParkedCar],
) -> tuple[list[Truth], list[ParkedCar]]:
    """Vehicles and lane cyclists: plan routes (some vehicles pull in to a free parking spot, some of the
    ``parked`` cars pull out), simulate over ``clock.sim`` (signal ``codes`` (S, L + 1)), resample to the
    recorded steps. Returns their truths and the cars still parked."""
    t, net = cfg.traffic, world.net
    spawns = spawn_vehicles(ix, rng, t, focus, SPAWN_RADIUS_M, KEEP_RADIUS_M)
    n_cyc = int(rng.integers(cfg.cyclists.count[0], cfg.cyclists.count[1] + 1))
    spawns += spawn_cyclists(ix, rng, cfg.cyclists, focus, 100.0, n_cyc)
    spawns += spawn_cyclists(ix, rng, cfg.cyclists, focus, 40.0, _boost(cfg, target_type, "cyclist"))
    duration = float(clock.sim[-1] - clock.sim[0])
    routes = []
    for sp in spawns:
        need = duration * max(net.lanes[sp.lane].speed_limit_mps * 1.3, 20.0) + 30.0  # routes outlast the scene
        raw = plan_route(ix, rng, sp.lane, sp.s_m, need, t)
        routes.append(build_route(ix, raw, rng, t.lateral, 1.0 if sp.kind == "vehicle" else 0.6, sp.right_offset_m))
    park_s, depart_s, parked = _curbside(ix, rng, cfg, clock, spawns, routes, parked)
    if not spawns:
        return [], parked
    drivers = sample_drivers(rng, t.driver, spawns, net, cfg.cyclists.speed_mps)
    facts = lane_facts(net, world.conflicts, {n for n in net.signal_plans if rng.random() < t.p_right_on_red})
    cl = np.array([c.lane for c in walkers.crossings], dtype=np.int64)
    cs = np.array([c.s_m for c in walkers.crossings])
    v0 = np.array([_start_speed(r, f, sp.length_m / 2) for r, f, sp in zip(routes, drivers.v_factor, spawns)])
    v0 *= rng.uniform(0.85, 1.0, len(routes)) * (depart_s == -np.inf)
    s0, v0 = _steady_start(
        net,
        routes,
        spawns,
        drivers,
        v0,
        np.isfinite(depart_s) | np.isfinite(park_s),
        _gate_kinds(codes[:1], facts)[0],
        float(clock.sim[0]),
        rng,
    )
    sim = TrafficSim(
        routes,
        drivers,
        facts,
        s0,
        v0,
        codes,
        crossing_blocked(walkers),
        cl,
        cs,
        rng,
        clock.sim_dt_s,
        t.driver.max_decel_mps2,
        park_s,
        depart_s,
    )
    s, v, alive = sim.run(clock.sim)
    s, v, alive = clock.resample(s), clock.resample(v), clock.resample_mask(alive)
    return [
        _route_truth(sp.kind, sp.length_m, sp.width_m, r, s[:, i], v[:, i], alive[:, i])
        for i, (sp, r) in enumerate(zip(spawns, routes))
    ], parked


def _steady_start(
    net,
    routes: list[Route],
    spawns: list,
    drivers,
    v0: np.ndarray,
    special: np.ndarray,
    gate_kind: np.ndarray,
    t0_s: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Start traffic as if it had been running: vehicles that would have reached a red light (during its red so
    far) or a stop sign (in the last few seconds) wait there, packed behind the stop line; those that would have
    queued during the last red of a light now green pull away one after the other; the others approaching
    an entry that is not open or green start slow enough to stop there; a vehicle behind
    another on its lane starts no faster than its gap allows (gap - min gap over the headway).

    v0: (N,) speeds drawn so far; special: (N,) parked cars about to pull out or cars about to pull in (left as
    they are); gate_kind: (L + 1,) G_* code of every lane at the first simulated time. Returns s0 (N,) route arc
    lengths (a queued vehicle moves up to its place in the queue) and v0 (N,)."""
    s0, v0 = np.zeros(len(routes)), v0.copy()
    approach: dict[int, list[tuple[float, int, int]]] = {}  # incoming lane -> (front distance, agent, gate lane)
    for i, (r, sp) in enumerate(zip(routes, spawns)):
        if sp.kind == "vehicle" and not special[i] and r.gates:
            gs, gl = r.gates[0]
            lane_in = int(r.lane[max(0, min(int((gs - 1.0) / ROUTE_DS_M), len(r.lane) - 1))])
            approach.setdefault(lane_in, []).append((gs - sp.length_m / 2, i, gl))
    for items in approach.values():
        items.sort()
        tail, queue_open, ahead = STOP_MARGIN_M, True, None  # ahead: (front distance, length, speed)
        for k, (dist, i, gl) in enumerate(items):
            length, kind = spawns[i].length_m, gate_kind[gl]
            green_s, red_s = open_for_s(net, gl, t0_s)
            if queue_open and green_s < DISCHARGE_S and red_s > 0 and dist - tail < max(v0[i], 6.0) * red_s:
                # queued during the last red, the queue now pulling away: one driver after the other
                moving_s = max(green_s - START_UP_S * (k + 1), 0.0)
                a, cruise = float(drivers.accel[i]), max(v0[i], 6.0)
                v0[i] = min(a * moving_s, cruise)
                s0[i] = max(dist - tail, 0.0) + v0[i] ** 2 / (2 * a) + cruise * max(moving_s - cruise / a, 0.0)
                tail = max(tail, dist) + length + float(drivers.min_gap[i])
                ahead = (dist - s0[i], length, v0[i])
                continue
            if queue_open and kind in (G_RED, G_STOP):
                waited = closed_for_s(net, gl, t0_s) if kind == G_RED else float(rng.uniform(0.0, 4.0))
                if dist - tail < max(v0[i], 6.0) * waited:  # it would have reached the end of the queue by now
                    s0[i], v0[i] = max(dist - tail, 0.0), 0.0
                    tail = max(tail, dist) + length + float(drivers.min_gap[i])
                    ahead = (dist - s0[i], length, 0.0)
                    continue
            queue_open = False
            if kind not in (G_OPEN, G_GREEN):  # an entry it may have to stop at: stoppable at START_DECEL_MPS2
                v0[i] = min(v0[i], float(np.sqrt(2.0 * START_DECEL_MPS2 * max(dist - tail, 0.0))))
            if ahead is not None:
                room = dist - ahead[0] - ahead[1] - float(drivers.min_gap[i])
                v0[i] = min(v0[i], ahead[2] + max(room, 0.0) / float(drivers.headway[i]))
            ahead = (dist, length, v0[i])
    return s0, v0


def _curbside(
    ix: RouteIndex,
    rng: np.random.Generator,
    cfg: SynthConfig,
    clock: Clock,
    spawns: list,
    routes: list,
    parked: list[ParkedCar],
) -> tuple[np.ndarray, np.ndarray, list[ParkedCar]]:
    """Turn some vehicles' routes into a free parking spot and some parked cars into movers pulling out
    (``spawns`` and ``routes`` grow in place). Returns park_s (N,) and depart_s (N,) for the traffic
    simulation and the cars still parked."""
    t, spots = cfg.traffic, ix.net.parking
    duration = float(clock.sim[-1] - clock.sim[0])
    park_s = np.full(len(spawns), np.inf)
    free = np.ones(len(spots), dtype=bool)
    free[[c.spot for c in parked]] = False
    for i, sp in enumerate(spawns):
        if sp.kind != "vehicle" or rng.random() >= t.p_pull_in:
            continue
        reach = 20.0 + duration * ix.net.lanes[sp.lane].speed_limit_mps
        got = pull_in(routes[i], spots, free, reach, rng)
        if got is not None:
            routes[i], spot, park_s[i] = got
            free[spot] = False
    depart = [-np.inf] * len(spawns)
    kept = []
    for car in parked:
        got = None
        if rng.random() < t.p_pull_out:
            got = pull_out(ix, car, spots[car.spot], duration, t, rng)
        if got is None:
            kept.append(car)
            continue
        spawns.append(got[0])
        routes.append(got[1])
        depart.append(float(rng.uniform(clock.sim[0] + 0.5, DEPART_BY_S)))
    park_s = np.concatenate([park_s, np.full(len(spawns) - len(park_s), np.inf)])
    return park_s, np.array(depart), kept


def _route_truth(
    kind: str, length: float, width: float, r: Route, s: np.ndarray, v: np.ndarray, alive: np.ndarray
) -> Truth:
    """Positions, headings and velocities of an agent at route arc lengths s (T,) moving at speeds v (T,)."""
    k = np.minimum((s / ROUTE_DS_M).astype(np.int64), len(r.xy) - 2)
    frac = s / ROUTE_DS_M - k
    xy = r.xy[k] * (1 - frac[:, None]) + r.xy[k + 1] * frac[:, None]
    heading = r.heading[k] * (1 - frac) + r.heading[k + 1] * frac
    vel = v[:, None] * np.column_stack([np.cos(heading), np.sin(heading)])
    return Truth("", kind, length, width, xy, heading, vel, alive)


def parked_truths(parked: list[ParkedCar], steps: int) -> list[Truth]:
    """Standing vehicles at their parking spots over the ``steps`` recorded steps."""
    return [
        Truth(
            "",
            "vehicle",
            c.length_m,
            c.width_m,
            np.tile(c.position, (steps, 1)),
            np.full(steps, c.heading),
            np.zeros((steps, 2)),
            np.ones(steps, dtype=bool),
            parked=True,
        )
        for c in parked
    ]


def _start_speed(route: Route, speed_factor: float, half_length_m: float) -> float:
    """A starting speed the route's first speed limit allows (junction entries: :func:`_steady_start`)."""
    return min(route.limit_mps[0] * speed_factor, 33.0)
