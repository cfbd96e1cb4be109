"""Vehicles that leave the lane map: pulling in to a free parking spot (at the curb, in a driveway or a parking
lot) and stopping there, and parked cars pulling out into traffic.

Real maps hold no lanes for these moves (Argoverse 2 has 13 % of moving-vehicle states off its lanes), so a
model that only ever saw lane following puts every goal on a lane. A move is a smooth curve (a cubic Hermite)
between a route sample and the spot; off the lanes nobody follows the vehicle (:data:`route.OFF_LANE`).
"""

from __future__ import annotations

import numpy as np

from densetnt.synth.config import TrafficConfig
from densetnt.synth.roads.geometry import hermite, unit, wrap
from densetnt.synth.roads.network import ParkingSpot
from densetnt.synth.traffic.agents import LaneSpawn, ParkedCar
from densetnt.synth.traffic.planning import RouteIndex, plan_route
from densetnt.synth.traffic.route import ROUTE_DS_M, Route, build_route, join_from, leave_at

MIN_RADIUS_M = 3.0  # tighter curves than this are not drivable: such a spot is not chosen
PAST_SPOT_M = 1.5  # the route runs on this far beyond the spot, so the vehicle stops before its end
DRIVEWAY_MPS, CURB_MPS = 3.5, 5.0  # speed limits off the lanes


def _off_lane_limit(spot: ParkingSpot) -> float:
    return DRIVEWAY_MPS if spot.in_driveway else CURB_MPS


def _driveway_approach_m(rng: np.random.Generator, dist_m: float) -> float:
    """Lane distance over which a car turns between the lane and a driveway spot ``dist_m`` away from it."""
    return float(rng.uniform(3.0, 6.0)) + 0.6 * dist_m


def _curve(p0: np.ndarray, h0: float, p1: np.ndarray, h1: float) -> np.ndarray:
    """(80, 2) Hermite curve from p0 heading h0 to p1 heading h1: a circular-looking arc for a turn, an S-bend
    with tangents as long as the chord for a sideways move."""
    turn = abs(float(wrap(h1 - h0)))
    return hermite(p0, h0, p1, h1, 80, None if turn > 0.5 else 1.0)


def _drivable(curve: np.ndarray) -> bool:
    """Whether a (P, 2) curve bends no tighter than MIN_RADIUS_M anywhere."""
    d = np.diff(curve, axis=0)
    seg = np.hypot(d[:, 0], d[:, 1])
    turn = np.abs(wrap(np.diff(np.arctan2(d[:, 1], d[:, 0]))))
    return bool(np.all(turn <= (seg[1:] + seg[:-1]) / 2 / MIN_RADIUS_M + 1e-9))


def _on_ground(curve: np.ndarray, lane, driveways) -> bool:
    """Whether every point of a (P, 2) curve off ``lane`` (beyond its width plus a parking strip, 2.6 m) lies in
    a driveway polygon: a car leaving a driveway spot cuts no corner over the curb."""
    d = np.min(
        np.hypot(curve[:, None, 0] - lane.centerline[None, :, 0], curve[:, None, 1] - lane.centerline[None, :, 1]),
        axis=1,
    )
    off = curve[d - lane.width_m > 2.4]
    inside = np.zeros(len(off), dtype=bool)
    for poly in driveways:
        a, b = poly.points, np.roll(poly.points, -1, axis=0)
        cross = (a[None, :, 1] > off[:, None, 1]) != (b[None, :, 1] > off[:, None, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            x = a[None, :, 0] + (off[:, None, 1] - a[None, :, 1]) * (b - a)[None, :, 0] / (b - a)[None, :, 1]
        inside |= (cross & (off[:, None, 0] < x)).sum(axis=1) % 2 == 1
    return bool(inside.all())


def _facing(spot: ParkingSpot, direction: np.ndarray) -> float:
    """The spot's heading or its reverse, whichever points along ``direction`` (2,)."""
    return spot.heading if np.dot(unit(spot.heading), direction) >= 0 else spot.heading + np.pi


def pull_in(
    route: Route, spots: list[ParkingSpot], free: np.ndarray, reach_m: float, rng: np.random.Generator
) -> tuple[Route, int, float] | None:
    """``route`` turned off into a free spot on its right within its first ``reach_m``: (route, spot index,
    route arc length of the spot), or None when no spot fits. free: (S,) bool."""
    idx = np.flatnonzero(free)
    k_hi = min(int(reach_m / ROUTE_DS_M), len(route.xy) - 1)
    k_lo = int(20.0 / ROUTE_DS_M)
    if idx.size == 0 or k_hi <= k_lo:
        return None
    pos = np.array([spots[i].position for i in idx])  # (C, 2)
    xy = route.xy[k_lo:k_hi]
    d2 = ((pos[:, None, :] - xy[None]) ** 2).sum(-1)  # (C, K)
    k = np.argmin(d2, axis=1)
    dist = np.sqrt(d2[np.arange(len(idx)), k])
    h = route.heading[k_lo + k]
    rel = pos - xy[k]
    right = (np.cos(h) * rel[:, 1] - np.sin(h) * rel[:, 0]) < 0
    ok = right & (dist > 1.2) & (dist < 35.0) & (k > 0) & (k < len(xy) - 1)
    for c in rng.permutation(np.flatnonzero(ok)):
        spot = spots[int(idx[c])]
        kk = k_lo + int(k[c])
        if spot.in_driveway:
            h_end = _facing(spot, rel[c])
            approach = _driveway_approach_m(rng, float(dist[c]))
        else:
            h_end = _facing(spot, unit(float(h[c])))
            if dist[c] > 4.5 or abs(wrap(h_end - h[c])) > 0.5:
                continue
            approach = float(rng.uniform(9.0, 16.0))
        j = kk - int(approach / ROUTE_DS_M)
        if j < 10:
            continue
        curve = _curve(route.xy[j], float(route.heading[j]), spot.position, h_end)
        curve = np.concatenate([curve, spot.position + np.outer([0.5, 1.0, PAST_SPOT_M], unit(h_end))])
        if not _drivable(curve):
            continue
        new = leave_at(route, j, curve, _off_lane_limit(spot))
        return new, int(idx[c]), new.length_m - PAST_SPOT_M
    return None


def pull_out(
    ix: RouteIndex, car: ParkedCar, spot: ParkingSpot, duration_s: float, cfg: TrafficConfig, rng: np.random.Generator
) -> tuple[LaneSpawn, Route] | None:
    """A route for parked ``car`` from its spot onto the nearest lane that has the spot on its right, then on
    along the lanes for as far as it could drive in ``duration_s``; None when no lane fits."""
    net = ix.net
    near = np.flatnonzero(ix.lanes.near(car.position, 25.0))
    best = None
    for li in near:
        lane = net.lanes[int(li)]
        if lane.type != "vehicle" or lane.is_intersection or lane.road < 0 or lane.slot < 0:
            continue
        d = np.hypot(*(lane.centerline - car.position).T)
        k = int(np.argmin(d))
        t = lane.centerline[min(k + 1, len(d) - 1)] - lane.centerline[max(k - 1, 0)]
        rel = car.position - lane.centerline[k]
        if t[0] * rel[1] - t[1] * rel[0] < 0 and (best is None or d[k] < best[0]):
            best = (float(d[k]), lane, k, t)
    if best is None:
        return None
    dist, lane, k, t = best
    approach = _driveway_approach_m(rng, dist) if spot.in_driveway else float(rng.uniform(8.0, 14.0))
    s_join = float(lane.s_cum[k]) + approach
    if s_join > lane.length_m - 1.0:
        return None
    raw = plan_route(ix, rng, lane.index, s_join, duration_s * max(lane.speed_limit_mps * 1.15, 8.0) + 10.0, cfg)
    route = build_route(ix, raw, rng, cfg.lateral, 1.0)
    h_start = _facing(spot, route.xy[0] - car.position if spot.in_driveway else t)
    curve = _curve(car.position, h_start, route.xy[0], float(route.heading[0]))
    if not _drivable(curve) or (spot.in_driveway and not _on_ground(curve, lane, net.driveways)):
        return None
    spawn = LaneSpawn("vehicle", lane.index, s_join, 0.0, car.length_m, car.width_m)
    return spawn, join_from(route, curve, _off_lane_limit(spot), float(lane.s_cum[k]))
