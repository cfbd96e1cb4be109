"""Route planning: a lane sequence with junction choices and lane changes (:mod:`densetnt.synth.traffic.route`
turns it into a drivable, resampled route).

Within one road direction every lane slot is an offset of the same reference samples, so a lane change is
a smooth blend between two slot polylines (a smoothstep over 3-6 s of driving).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt.synth.config import TrafficConfig
from densetnt.synth.roads.geometry import PolylineIndex, arc_length
from densetnt.synth.roads.network import RoadNetwork
from densetnt.synth.roads.roads import BIKE, POCKET


@dataclass
class RoadDir:
    """All lane slots of one road direction sampled at the reference indices k = 0..K-1.

    points: (S, K, 2); lane: (S, K) lane index per sample; lane_s: (S, K) arc length on that lane.
    Slot row r holds slot ``slots[r]``. The pocket, if any, covers k >= pocket_k0 (arrays (K - k0, ...)).
    """

    slots: list[int]
    points: np.ndarray
    lane: np.ndarray
    lane_s: np.ndarray
    pocket_k0: int
    pocket_points: np.ndarray | None
    pocket_s: np.ndarray | None
    pocket_lane: int
    speed_mps: float

    def row(self, slot: int) -> int:
        return self.slots.index(slot)


@dataclass
class RouteIndex:
    """Lane slots per road direction plus per-lane arrays: speed limit (L,), is_junction (L,) bool."""

    net: RoadNetwork
    roads: dict[tuple[int, int], RoadDir]
    limits: np.ndarray
    is_junction: np.ndarray
    lanes: PolylineIndex
    walkways: PolylineIndex


def index_roads(net: RoadNetwork) -> RouteIndex:
    groups: dict[tuple[int, int], dict[int, list[int]]] = {}
    for lane in net.lanes:
        if lane.road >= 0:
            groups.setdefault((lane.road, lane.direction), {}).setdefault(lane.slot, []).append(lane.index)
    roads = {}
    for key, by_slot in groups.items():
        slots = sorted(s for s in by_slot if s != POCKET)
        k_last = max(net.lanes[i].k0 + len(net.lanes[i].centerline) - 1 for i in by_slot[slots[0]])
        pts = np.zeros((len(slots), k_last + 1, 2))
        tag = np.zeros((len(slots), k_last + 1), dtype=np.int64)
        ls = np.zeros((len(slots), k_last + 1))
        for r, slot in enumerate(slots):
            for i in sorted(by_slot[slot], key=lambda i: net.lanes[i].k0):
                lane = net.lanes[i]
                k0, n = lane.k0, len(lane.centerline)
                pts[r, k0 : k0 + n] = lane.centerline
                tag[r, k0 : k0 + n] = i
                ls[r, k0 : k0 + n] = lane.s_cum
        pocket = by_slot.get(POCKET, [-1])[0]
        pl = net.lanes[pocket] if pocket >= 0 else None
        roads[key] = RoadDir(
            slots,
            pts,
            tag,
            ls,
            pl.k0 if pl else -1,
            pl.centerline if pl else None,
            pl.s_cum if pl else None,
            pocket,
            net.lanes[by_slot[slots[-1]][0]].speed_limit_mps,
        )
    limits = np.array([ln.speed_limit_mps for ln in net.lanes])
    return RouteIndex(
        net,
        roads,
        limits,
        np.array([ln.is_intersection for ln in net.lanes], dtype=bool),
        PolylineIndex([ln.centerline for ln in net.lanes]),
        PolylineIndex([w.points for w in net.walkways]),
    )


@dataclass
class RawRoute:
    """Planned route points (R, 2) with, per point, the lane it counts as on and the arc length there, and
    during a lane change the other lane it overlaps (-1 otherwise) and the arc length on that one."""

    points: np.ndarray
    lane: np.ndarray
    lane_s: np.ndarray
    lane2: np.ndarray
    lane2_s: np.ndarray


def plan_route(
    ix: RouteIndex, rng: np.random.Generator, lane: int, s_m: float, min_length_m: float, cfg: TrafficConfig
) -> RawRoute:
    """Drive from arc length ``s_m`` on ``lane`` for at least ``min_length_m`` (straight on past the map's edge)."""
    net = ix.net
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    total, cur, s_start, ring_steps = 0.0, lane, s_m, 0
    while total < min_length_m and cur >= 0 and len(parts) < 40:
        ln = net.lanes[cur]
        k = int(min(np.searchsorted(ln.s_cum, s_start), len(ln.s_cum) - 2))
        if ln.road >= 0:
            rd = ix.roads[(ln.road, ln.direction)]
            part, nxt = _road_leg(ix, rng, rd, ln.slot, ln.k0 + k, cfg, ln.slot == POCKET)
        else:
            part = (ln.centerline[k:], np.full(len(ln.centerline) - k, cur), ln.s_cum[k:])
            nxt, ring_steps = _next_junction_lane(net, rng, cur, ring_steps)
        if len(part) == 3:
            part = (*part, np.full(len(part[0]), -1), np.zeros(len(part[0])))
        parts.append(part)
        total += float(arc_length(part[0])[-1])
        cur, s_start = nxt, 0.0
    pts = np.concatenate([p[0] for p in parts])
    keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-6])
    cols = [np.concatenate([p[c] for p in parts])[keep] for c in range(1, 5)]
    raw = RawRoute(pts[keep], *cols)
    if cur < 0 and total < min_length_m:
        raw = _beyond_the_map(raw, min_length_m - total)
    return raw


def _beyond_the_map(raw: RawRoute, extra_m: float) -> RawRoute:
    """``raw`` driven on straight past its last point for ``extra_m`` (m), on its last lane (arc length there
    extrapolated). Where the network ends the world does not: real roads run on past a recorded map's edge and a
    car there drives on out of sensor range, so it must not vanish (or brake) at the edge of the synthetic map."""
    if len(raw.points) < 2 or extra_m <= 0:
        return raw
    d = raw.points[-1] - raw.points[-2]
    u = d / max(float(np.hypot(*d)), 1e-9)
    step = np.arange(1, int(np.ceil(extra_m)) + 1, dtype=np.float64)  # (E,) m past the last point, 1 m apart
    n = len(step)
    return RawRoute(
        np.concatenate([raw.points, raw.points[-1] + step[:, None] * u]),
        np.concatenate([raw.lane, np.full(n, raw.lane[-1])]),
        np.concatenate([raw.lane_s, raw.lane_s[-1] + step]),
        np.concatenate([raw.lane2, np.full(n, -1)]),
        np.concatenate([raw.lane2_s, np.zeros(n)]),
    )


def _next_junction_lane(net: RoadNetwork, rng: np.random.Generator, cur: int, ring_steps: int) -> tuple[int, int]:
    succ = net.lanes[cur].successors
    if not succ:
        return -1, ring_steps
    if len(succ) == 1:
        return succ[0], ring_steps
    exits = [s for s in succ if net.lanes[s].is_intersection]
    ring = [s for s in succ if not net.lanes[s].is_intersection]
    take_exit = exits and (not ring or ring_steps >= 8 or (ring_steps >= 1 and rng.random() < 0.45))
    return (exits[0] if take_exit else ring[0]), ring_steps + 1


def _road_leg(
    ix: RouteIndex, rng: np.random.Generator, rd: RoadDir, slot: int, k_start: int, cfg: TrafficConfig, on_pocket: bool
):
    """Points from reference index k_start to the end of the road direction, and the connector taken next."""
    net = ix.net
    k_last = rd.points.shape[1] - 1
    if on_pocket:
        k = k_start - rd.pocket_k0
        lane = rd.pocket_lane
        return (
            rd.pocket_points[k:],
            np.full(len(rd.pocket_points) - k, lane),
            net.lanes[lane].s_cum[k:],
        ), _choose_from(net, rng, [lane], cfg)
    if slot == BIKE:
        r = rd.slots.index(BIKE)
        end = int(rd.lane[r, -1])
        return (rd.points[r, k_start:], rd.lane[r, k_start:], rd.lane_s[r, k_start:]), _choose_from(
            net, rng, [end], cfg
        )
    options = [o for o in _options(net, rd) if not o[2] or k_start < rd.pocket_k0 - 5]
    if not options:
        r = rd.slots.index(slot)
        return (rd.points[r, k_start:], rd.lane[r, k_start:], rd.lane_s[r, k_start:]), -1
    target, connector, pocket = _pick_option(rng, options, slot, cfg)
    k_end = rd.pocket_k0 if pocket else k_last
    v_est = max(5.0, 0.85 * rd.speed_mps)
    sigma = _lateral_plan(rng, slot, target, k_start, k_end, v_est, cfg)
    if sigma is None:
        own = [o for o in options if o[0] == slot and not o[2]]
        if not own:
            r = rd.slots.index(slot)
            return (rd.points[r, k_start:], rd.lane[r, k_start:], rd.lane_s[r, k_start:]), -1
        target, connector, pocket, _turn = own[int(rng.integers(len(own)))]
        k_end, sigma = k_last, np.full(k_last + 1 - k_start, float(slot))
    return _blend(rd, sigma, k_start, pocket), connector


def _options(net: RoadNetwork, rd: RoadDir) -> list[tuple[int, int, bool, str]]:
    """(approach slot, connector, via pocket, turn) for every movement out of this road direction."""
    out = []
    for r, slot in enumerate(rd.slots):
        if slot == BIKE:
            continue
        for c in net.lanes[int(rd.lane[r, -1])].successors:
            out.append((slot, c, False, net.lanes[c].turn))
    if rd.pocket_lane >= 0:
        for c in net.lanes[rd.pocket_lane].successors:
            out.append((0, c, True, net.lanes[c].turn))
    return out


def _pick_option(rng: np.random.Generator, options, slot: int, cfg: TrafficConfig):
    turns = sorted({o[3] for o in options})
    w = np.array([cfg.turn_weights.get(t, 0.05) if t else 0.05 for t in turns]) + 1e-9
    turn = turns[int(rng.choice(len(turns), p=w / w.sum()))]
    cands = [o for o in options if o[3] == turn]
    dist = np.array([abs(o[0] - slot) for o in cands])
    if rng.random() < cfg.p_lane_change:
        choice = cands[int(rng.integers(len(cands)))]
    else:
        near = [c for c, d in zip(cands, dist) if d == dist.min()]
        choice = near[int(rng.integers(len(near)))]
    return choice[0], choice[1], choice[2]


def _choose_from(net: RoadNetwork, rng: np.random.Generator, lanes: list[int], cfg: TrafficConfig) -> int:
    succ = [c for lane in lanes for c in net.lanes[lane].successors]
    if not succ:
        return -1
    w = np.array([cfg.turn_weights.get(net.lanes[c].turn, 0.05) for c in succ]) + 1e-9
    return succ[int(rng.choice(len(succ), p=w / w.sum()))]


def _lateral_plan(
    rng: np.random.Generator, slot: int, target: int, k_start: int, k_end: int, v_est: float, cfg: TrafficConfig
) -> np.ndarray | None:
    """(k_end + 1 - k_start,) continuous slot position per reference sample, or None if it cannot fit."""
    n = k_end - k_start
    sigma = np.full(n + 1, float(slot))
    changes = abs(target - slot)
    if changes == 0:
        return sigma
    room = n - 10.0
    length = float(rng.uniform(*cfg.lane_change_s)) * v_est
    if changes * length > room:
        length = room / changes
        if length < 2.5 * v_est or length < 15.0:
            return None
    step = np.sign(target - slot)
    start = float(rng.uniform(3.0, max(3.0, room - changes * length + 3.0)))
    k = np.arange(n + 1, dtype=np.float64)
    for c in range(changes):
        t = np.clip((k - start - c * length) / length, 0.0, 1.0)
        sigma += step * (3 * t**2 - 2 * t**3)
    return sigma


def _blend(rd: RoadDir, sigma: np.ndarray, k_start: int, pocket: bool):
    """Points between vehicle slots at continuous slot position ``sigma`` (one per reference sample)."""
    k = np.arange(k_start, k_start + len(sigma))
    row0, top = rd.row(0), max(s for s in rd.slots)
    lo = np.floor(sigma).astype(np.int64)
    frac = (sigma - lo)[:, None]
    hi = np.minimum(lo + 1, top)
    pts = (1 - frac) * rd.points[row0 + lo, k] + frac * rd.points[row0 + hi, k]
    upper = frac[:, 0] >= 0.5
    near, other = row0 + np.where(upper, hi, lo), row0 + np.where(upper, lo, hi)
    tag, ls = rd.lane[near, k], rd.lane_s[near, k]
    changing = (frac[:, 0] > 0.02) & (frac[:, 0] < 0.98)
    tag2, ls2 = np.where(changing, rd.lane[other, k], -1), rd.lane_s[other, k]
    if pocket:
        n = len(rd.pocket_points)
        pts = np.concatenate([pts, rd.pocket_points[1:]])
        tag = np.concatenate([tag, np.full(n - 1, rd.pocket_lane)])
        ls = np.concatenate([ls, rd.pocket_s[1:]])
        tag2, ls2 = np.concatenate([tag2, np.full(n - 1, -1)]), np.concatenate([ls2, np.zeros(n - 1)])
    return pts, tag, ls, tag2, ls2
