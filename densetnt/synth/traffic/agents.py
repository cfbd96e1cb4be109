"""Who is in the scene: moving vehicles and cyclists on lanes, parked vehicles, pedestrians on sidewalks."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt.synth.config import CyclistConfig, DriverConfig, PedestrianConfig, TrafficConfig
from densetnt.synth.roads.geometry import arc_length
from densetnt.synth.roads.network import RoadNetwork
from densetnt.synth.traffic.pedestrians import WalkPlan, finish_walk, jaywalk_path, plan_walk, walk_graph
from densetnt.synth.traffic.planning import RouteIndex
from densetnt.synth.traffic.simulation import Drivers

# (probability, length range m, width range m)
VEHICLE_SIZES = (
    (0.62, (4.1, 4.95), (1.72, 1.95)),
    (0.27, (4.8, 5.9), (1.88, 2.12)),
    (0.07, (5.9, 8.5), (2.0, 2.45)),
    (0.04, (10.0, 13.0), (2.45, 2.6)),
)
PED_SIZE = ((0.45, 0.95), (0.45, 0.95))
BIKE_SIZE = ((1.55, 2.0), (0.55, 0.85))


@dataclass
class LaneSpawn:
    """An agent that follows lanes: start lane and arc length, sideways offset to the right (cyclists)."""

    kind: str
    lane: int
    s_m: float
    right_offset_m: float
    length_m: float
    width_m: float


def vehicle_sizes(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 2) length and width of n vehicles drawn from a car/SUV/van/bus mix."""
    p = np.array([c[0] for c in VEHICLE_SIZES])
    kind = rng.choice(len(p), size=n, p=p / p.sum())
    lo = np.array([[c[1][0], c[2][0]] for c in VEHICLE_SIZES])[kind]
    hi = np.array([[c[1][1], c[2][1]] for c in VEHICLE_SIZES])[kind]
    return lo + (hi - lo) * rng.random((n, 2))


def spawn_vehicles(
    ix: RouteIndex, rng: np.random.Generator, cfg: TrafficConfig, focus: np.ndarray, radius_m: float, keep_m: float
) -> list[LaneSpawn]:
    """Vehicles on the road lanes near ``focus``, Poisson per lane, at least ~4 m apart bumper to bumper (none
    inside junctions: they enter them during the warm-up, under the junction's rules).

    Beyond ``keep_m`` only vehicles heading towards the focus are kept (the others never come into view).
    """
    net = ix.net
    density = float(rng.uniform(*cfg.vehicles_per_lane_km)) / 1000.0
    near = ix.lanes.near(focus, radius_m)
    lanes = [ln for ln in net.lanes if ln.type == "vehicle" and near[ln.index] and not ln.is_intersection]
    lam = np.array([density * ln.length_m for ln in lanes])
    counts = rng.poisson(lam)
    sizes = vehicle_sizes(rng, int(counts.sum()))
    out: list[LaneSpawn] = []
    used = 0
    for lane, count in zip(lanes, counts):
        if count == 0:
            continue
        s = np.sort(rng.uniform(0.0, lane.length_m, count))
        pts = lane.centerline[np.minimum(np.searchsorted(lane.s_cum, s), len(lane.centerline) - 1)]
        heading_vec = lane.centerline[-1] - lane.centerline[0]
        before_junction = any(ix.is_junction[c] for c in lane.successors)
        last = -np.inf
        for x, (length, width), p in zip(s, sizes[used : used + count], pts):
            if x - last < length + 3.5 or (before_junction and x > lane.length_m - length / 2 - 2.0):
                continue
            last = x
            to_focus = focus - p
            if np.hypot(*to_focus) > keep_m and np.dot(to_focus, heading_vec) < 0:
                continue
            out.append(LaneSpawn("vehicle", lane.index, float(x), 0.0, float(length), float(width)))
        used += count
    if len(out) > cfg.max_vehicles:
        keep = rng.choice(len(out), cfg.max_vehicles, replace=False)
        out = [out[i] for i in sorted(keep)]
    return out


def spawn_cyclists(
    ix: RouteIndex, rng: np.random.Generator, cfg: CyclistConfig, focus: np.ndarray, radius_m: float, count: int
) -> list[LaneSpawn]:
    """Cyclists in bike lanes, or at the right edge of the outer lane (of slower roads when there are any)."""
    near = ix.lanes.near(focus, radius_m)
    lanes = [ln for ln in ix.net.lanes if near[ln.index]]
    bike = [ln for ln in lanes if ln.type == "bike"]
    outer = [ln for ln in lanes if ln.type == "vehicle" and ln.road >= 0 and not ln.right and ln.slot >= 0]
    edge = [ln for ln in outer if ln.speed_limit_mps < 16.0] or outer
    out = []
    for _ in range(count):
        pool = bike if bike and (not edge or rng.random() < 0.75) else edge
        if not pool:
            break
        lane = pool[int(rng.integers(len(pool)))]
        offset = 0.0 if lane.type == "bike" else max(0.0, lane.width_m / 2 - 0.75)
        length, width = (float(rng.uniform(*r)) for r in BIKE_SIZE)
        out.append(LaneSpawn("cyclist", lane.index, float(rng.uniform(0, lane.length_m)), offset, length, width))
    return out


def sample_drivers(
    rng: np.random.Generator,
    cfg: DriverConfig,
    spawns: list[LaneSpawn],
    net: RoadNetwork,
    cyclist_speed_mps: tuple[float, float],
) -> Drivers:
    """Per-agent parameters: cars from ``cfg``, cyclists from fixed gentler ranges (their desired speed drawn
    from ``cyclist_speed_mps``)."""
    n = len(spawns)
    cyc = np.array([sp.kind == "cyclist" for sp in spawns], dtype=bool)

    def u(r: tuple[float, float]) -> np.ndarray:
        return rng.uniform(r[0], r[1], n)

    v_factor = np.where(
        cyc,
        rng.uniform(*cyclist_speed_mps, n) / np.array([max(net.lanes[sp.lane].speed_limit_mps, 3.0) for sp in spawns]),
        u(cfg.speed_factor),
    )
    edge = np.array([sp.right_offset_m > 0 and net.lanes[sp.lane].width_m >= 3.3 for sp in spawns], dtype=bool)
    return Drivers(
        v_factor=v_factor,
        accel=np.where(cyc, u((0.6, 1.3)), u(cfg.accel_mps2)),
        decel=np.where(cyc, u((1.2, 2.2)), u(cfg.decel_mps2)),
        headway=np.where(cyc, u((0.8, 1.5)), u(cfg.headway_s)),
        min_gap=np.where(cyc, u((1.0, 1.8)), u(cfg.min_gap_m)),
        lat_accel=np.where(cyc, u((1.2, 2.2)), u(cfg.lat_accel_mps2)),
        length=np.array([sp.length_m for sp in spawns]),
        wait_s=u(cfg.stop_wait_s),
        rolling=rng.random(n) < cfg.p_rolling_stop,
        gap_s=u(cfg.gap_time_s),
        noise=np.full(n, cfg.accel_noise_mps2) * np.where(cyc, 0.6, 1.0),
        invisible_to_cars=edge,
        is_car=~cyc,
        brake_start=np.where(cyc, u((0.8, 1.5)), u(cfg.brake_start_mps2)),
    )


@dataclass(frozen=True)
class ParkedCar:
    """A parked vehicle in parking spot ``spot`` (an index into the network's spots): position (2,), heading."""

    spot: int
    position: np.ndarray
    heading: float
    length_m: float
    width_m: float


def parked_vehicles(
    net: RoadNetwork, rng: np.random.Generator, cfg: TrafficConfig, focus: np.ndarray, radius_m: float
) -> list[ParkedCar]:
    """The parked vehicles within ``radius_m`` of ``focus`` (a random share of the spots, cars that fit)."""
    occupancy = float(rng.uniform(*cfg.parking_occupancy))
    out = []
    sizes = vehicle_sizes(rng, len(net.parking))
    for i, (spot, (length, width)) in enumerate(zip(net.parking, sizes)):
        if np.hypot(*(spot.position - focus)) > radius_m or rng.random() > occupancy:
            continue
        if length > spot.max_length_m:
            continue
        heading = spot.heading + rng.normal(0.0, 0.03)
        along = np.array([np.cos(heading), np.sin(heading)])
        pos = spot.position + along * rng.normal(0.0, 0.4) + np.array([-along[1], along[0]]) * rng.normal(0.0, 0.1)
        out.append(ParkedCar(i, pos, float(heading), float(length), float(width)))
    return out


def spawn_walkers(
    ix: RouteIndex,
    rng: np.random.Generator,
    cfg: PedestrianConfig,
    focus: np.ndarray,
    radius_m: float,
    count: int,
    duration_s: float,
    kind: str = "pedestrian",
    speed_mps: tuple[float, float] | None = None,
) -> list[WalkPlan]:
    """Walkers on sidewalks near ``focus``; groups share a path side by side."""
    net = ix.net
    close = ix.walkways.near(focus, radius_m)
    near = [i for i, w in enumerate(net.walkways) if w.crosswalk < 0 and close[i]]
    if not near:
        return []
    weights = np.array([arc_length(net.walkways[i].points)[-1] for i in near])
    adj = walk_graph(net)
    out: list[WalkPlan] = []
    while len(out) < count:
        w = near[int(rng.choice(len(near), p=weights / weights.sum()))]
        speed = _walk_speed(rng, cfg) if speed_mps is None else float(rng.uniform(*speed_mps))
        standing = kind == "pedestrian" and rng.random() < cfg.p_standing
        path, waits = plan_walk(
            net,
            adj,
            rng,
            w,
            float(rng.random()),
            bool(rng.random() < 0.5),
            0.5 if standing else speed * duration_s + 5.0,
            cfg,
        )
        jay = None
        if standing:
            path = path[:2]
        elif kind == "pedestrian" and net.sidewalk_pairs and rng.random() < cfg.p_jaywalk:
            pairs = [p for p in net.sidewalk_pairs if close[p[0]] or close[p[1]]] or net.sidewalk_pairs
            path, jay = jaywalk_path(net, rng, pairs[int(rng.integers(len(pairs)))], speed * duration_s)
            waits = []
        xy, head, curv = finish_walk(path)
        pause = _pause(rng, cfg, duration_s) if kind == "pedestrian" else (np.inf, np.inf)
        members = 1 + (int(rng.integers(1, 3)) if kind == "pedestrian" and rng.random() < cfg.p_group else 0)
        sides = [0.0, 0.65, -0.65][:members]
        base_lat = float(rng.uniform(-0.4, 0.4))
        for lat in sides:
            out.append(
                WalkPlan(
                    xy,
                    head,
                    curv,
                    np.array(waits).reshape(-1, 3),
                    speed * rng.uniform(0.97, 1.03),
                    pause,
                    base_lat + lat,
                    kind,
                    standing,
                    jay,
                )
            )
    return out[:count]


def _walk_speed(rng: np.random.Generator, cfg: PedestrianConfig) -> float:
    r = rng.random()
    if r < cfg.p_slow:
        return float(rng.uniform(0.5, cfg.speed_mps[0]))
    if r < cfg.p_slow + cfg.p_jogger:
        return float(rng.uniform(2.3, 3.3))
    return float(rng.uniform(*cfg.speed_mps))


def _pause(rng: np.random.Generator, cfg: PedestrianConfig, duration_s: float) -> tuple[float, float]:
    if rng.random() >= cfg.p_pause:
        return (np.inf, np.inf)
    start = float(rng.uniform(-2.0, duration_s))
    return (start, start + float(rng.uniform(1.0, 4.0)))
