"""Road network topologies: junction nodes and the roads between them (or out to the map's edge).

A layout is drawn in a local frame around the origin; the whole world is rotated and moved at the end.
Road centre polylines here run from node centre to node centre (or to the map edge); junction building
trims them back to the stop lines.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt.synth.config import LAYOUTS, MapConfig
from densetnt.synth.roads.geometry import arc, hermite, resample, unit

MPH = 0.44704
# road class -> (lane-count weights for 1, 2, 3 lanes, speed limits in mph)
CLASSES = {
    "expressway": ((0.0, 0.5, 0.5), (45, 50, 55, 60)),
    "arterial": ((0.15, 0.6, 0.25), (35, 40, 45, 50, 55)),
    "collector": ((0.55, 0.45, 0.0), (25, 30, 35, 40)),
    "local": ((1.0, 0.0, 0.0), (20, 25, 25, 30)),
}
CLASS_RANK = {"expressway": 4, "arterial": 3, "collector": 2, "local": 1}


@dataclass
class RoadSpec:
    """One road: centre polyline ``path`` (K, 2) from end a to end b; node index per end (-1: map edge)."""

    path: np.ndarray
    node_a: int
    node_b: int
    road_class: str
    n_fwd: int
    n_bwd: int
    lane_width_m: float
    median_m: float
    speed_limit_mps: float
    bike: bool
    parking_right: bool
    parking_left: bool
    sidewalk_m: float
    bike_width_m: float
    parking_width_m: float


@dataclass
class NodeSpec:
    center: np.ndarray
    kind: str  # "junction" or "roundabout"


@dataclass
class Layout:
    name: str
    nodes: list[NodeSpec]
    roads: list[RoadSpec]


def make_layout(rng: np.random.Generator, cfg: MapConfig) -> Layout:
    names = [n for n in LAYOUTS if cfg.layout_weights.get(n, 0.0) > 0]
    w = np.array([cfg.layout_weights[n] for n in names])
    name = names[int(rng.choice(len(names), p=w / w.sum()))]
    build = {
        "cross": _cross,
        "tee": _tee,
        "corridor": _corridor,
        "grid": _grid,
        "roundabout": _roundabout,
        "bend": _bend,
    }[name]
    nodes, roads = build(rng, cfg)
    return Layout(name, nodes, roads)


def sample_road(
    rng: np.random.Generator, cfg: MapConfig, path: np.ndarray, a: int, b: int, road_class: str, one_way_ok: bool = True
) -> RoadSpec:
    """A road of ``road_class`` along ``path`` with a random cross-section."""
    lane_w, limits = CLASSES[road_class]
    n = int(rng.choice(3, p=lane_w)) + 1
    n_fwd, n_bwd = n, n
    major = road_class in ("arterial", "expressway")
    if major and rng.random() < 0.3:
        n_bwd = max(1, n + int(rng.choice([-1, 1])))
    if one_way_ok and not major and rng.random() < cfg.p_one_way:
        n_fwd, n_bwd = min(3, n + 1), 0
        if rng.random() < 0.5:
            n_fwd, n_bwd = 0, n_fwd
    width = float(rng.uniform(*cfg.lane_width_m))
    if road_class == "local":
        width = float(min(width + rng.uniform(0.0, 0.6), cfg.lane_width_m[1]))
    two_way = n_fwd > 0 and n_bwd > 0
    median = (
        float(rng.uniform(*cfg.median_width_m))
        if two_way and road_class != "local" and rng.random() < cfg.p_median
        else 0.0
    )
    parking = cfg.p_parking * {"local": 1.5, "expressway": 0.0}.get(road_class, 0.7)
    return RoadSpec(
        path=path,
        node_a=a,
        node_b=b,
        road_class=road_class,
        n_fwd=n_fwd,
        n_bwd=n_bwd,
        lane_width_m=width,
        median_m=median,
        speed_limit_mps=float(rng.choice(limits)) * MPH,
        bike=road_class not in ("local", "expressway") and rng.random() < cfg.p_bike_lane,
        parking_right=rng.random() < parking,
        parking_left=rng.random() < parking,
        sidewalk_m=float(rng.uniform(*cfg.sidewalk_width_m)),
        bike_width_m=float(rng.uniform(*cfg.bike_lane_width_m)),
        parking_width_m=float(rng.uniform(*cfg.parking_width_m)),
    )


def arm_path(rng: np.random.Generator, cfg: MapConfig, center: np.ndarray, angle: float) -> np.ndarray:
    """A road from a node centre out to the map edge: straight first, sometimes bending further out."""
    length = float(rng.uniform(*cfg.arm_length_m))
    straight = float(rng.uniform(45.0, max(50.0, 0.7 * length)))
    p1 = center + straight * unit(angle)
    if rng.random() >= cfg.p_curved_arm or length - straight < 20:
        return resample(np.stack([center, center + length * unit(angle)]), 2.0)
    turn = float(rng.uniform(0.25, 1.4)) * float(rng.choice([-1.0, 1.0]))
    radius = float(np.clip((length - straight) / abs(turn) * rng.uniform(0.3, 0.9), 30.0, 400.0))
    normal = angle + np.sign(turn) * np.pi / 2
    c = p1 + radius * unit(normal)
    a0 = normal + np.pi
    bend = arc(c, radius, a0, a0 + turn, 2.0)
    tail = max(0.0, length - straight - radius * abs(turn))
    end = bend[-1] + tail * unit(angle + turn)
    return resample(np.concatenate([center[None], bend, end[None]]), 2.0)


def _link(rng: np.random.Generator, pa: np.ndarray, pb: np.ndarray) -> np.ndarray:
    """A road between two node centres, sometimes gently curved."""
    chord = pb - pa
    h = float(np.arctan2(chord[1], chord[0]))
    d = float(np.hypot(*chord))
    if rng.random() < 0.6:
        return resample(np.stack([pa, pb]), 2.0)
    bow = float(rng.uniform(-0.2, 0.2))
    return resample(hermite(pa, h + bow, pb, h - bow, max(8, int(d / 2)), scale=1.0), 2.0)


def _jitter(rng: np.random.Generator, deg: float) -> float:
    return float(np.deg2rad(rng.normal(0.0, deg)))


def _classes(rng: np.random.Generator) -> tuple[str, str]:
    pairs = [
        ("arterial", "arterial"),
        ("arterial", "collector"),
        ("arterial", "local"),
        ("collector", "collector"),
        ("collector", "local"),
        ("local", "local"),
    ]
    return pairs[int(rng.choice(len(pairs), p=[0.22, 0.22, 0.14, 0.16, 0.14, 0.12]))]


def _star(
    rng: np.random.Generator, cfg: MapConfig, center: np.ndarray, node: int, angles: list[float], classes: list[str]
) -> list[RoadSpec]:
    return [sample_road(rng, cfg, arm_path(rng, cfg, center, a), node, -1, c) for a, c in zip(angles, classes)]


def _cross(rng, cfg):
    base = float(rng.uniform(0, 2 * np.pi))
    main, cross = _classes(rng)
    angles = [base + k * np.pi / 2 + _jitter(rng, 7.0) for k in range(4)]
    return [NodeSpec(np.zeros(2), "junction")], _star(rng, cfg, np.zeros(2), 0, angles, [main, cross, main, cross])


def _tee(rng, cfg):
    base = float(rng.uniform(0, 2 * np.pi))
    main, side = _classes(rng)
    stem = base + np.pi / 2 + _jitter(rng, 14.0)
    angles = [base + _jitter(rng, 4.0), stem, base + np.pi + _jitter(rng, 4.0)]
    return [NodeSpec(np.zeros(2), "junction")], _star(rng, cfg, np.zeros(2), 0, angles, [main, side, main])


def _corridor(rng, cfg):
    count = int(rng.choice([2, 3], p=[0.65, 0.35]))
    main, _ = _classes(rng)
    xs = np.cumsum([0.0] + [float(rng.uniform(*cfg.block_length_m)) for _ in range(count - 1)])
    centers = [np.array([x - xs[-1] / 2, rng.normal(0.0, 4.0)]) for x in xs]
    nodes = [NodeSpec(c, "junction") for c in centers]
    roads = [
        sample_road(rng, cfg, arm_path(rng, cfg, centers[0], np.pi + _jitter(rng, 4)), 0, -1, main),
        sample_road(rng, cfg, arm_path(rng, cfg, centers[-1], _jitter(rng, 4)), count - 1, -1, main),
    ]
    template = roads[0]
    east = roads[1]
    east.n_fwd, east.n_bwd, east.lane_width_m, east.median_m = (
        template.n_bwd,
        template.n_fwd,
        template.lane_width_m,
        template.median_m,
    )
    for i in range(count - 1):
        link = sample_road(rng, cfg, _link(rng, centers[i], centers[i + 1]), i, i + 1, main, one_way_ok=False)
        link.n_fwd, link.n_bwd = template.n_bwd, template.n_fwd
        link.lane_width_m, link.median_m, link.bike = template.lane_width_m, template.median_m, template.bike
        link.speed_limit_mps = template.speed_limit_mps
        roads.append(link)
    for i, c in enumerate(centers):
        side = str(rng.choice(["collector", "local"], p=[0.4, 0.6]))
        sides = [s for s in (1.0, -1.0) if rng.random() < 0.75] or [float(rng.choice([1.0, -1.0]))]
        for sgn in sides:
            angle = sgn * np.pi / 2 + _jitter(rng, 10.0)
            roads.append(sample_road(rng, cfg, arm_path(rng, cfg, c, angle), i, -1, side))
    return nodes, roads


def _grid(rng, cfg):
    lx, ly = (float(rng.uniform(*cfg.block_length_m)) for _ in range(2))
    centers = [np.array([x, y]) + rng.normal(0.0, 3.0, 2) for y in (-ly / 2, ly / 2) for x in (-lx / 2, lx / 2)]
    nodes = [NodeSpec(c, "junction") for c in centers]
    cls_x, cls_y = _classes(rng)
    roads = []
    for a, b, cls in ((0, 1, cls_x), (2, 3, cls_x), (0, 2, cls_y), (1, 3, cls_y)):
        roads.append(sample_road(rng, cfg, _link(rng, centers[a], centers[b]), a, b, cls))
    outward = {0: (np.pi, -np.pi / 2), 1: (0.0, -np.pi / 2), 2: (np.pi, np.pi / 2), 3: (0.0, np.pi / 2)}
    for i, (ax, ay) in outward.items():
        roads.append(sample_road(rng, cfg, arm_path(rng, cfg, centers[i], ax + _jitter(rng, 5)), i, -1, cls_x))
        roads.append(sample_road(rng, cfg, arm_path(rng, cfg, centers[i], ay + _jitter(rng, 5)), i, -1, cls_y))
    return nodes, roads


def _roundabout(rng, cfg):
    base = float(rng.uniform(0, 2 * np.pi))
    count = int(rng.choice([3, 4, 5], p=[0.3, 0.6, 0.1]))
    angles = [base + 2 * np.pi * k / count + _jitter(rng, 8.0) for k in range(count)]
    roads = []
    for a in angles:
        road = sample_road(
            rng,
            cfg,
            arm_path(rng, cfg, np.zeros(2), a),
            0,
            -1,
            str(rng.choice(["collector", "local"])),
            one_way_ok=False,
        )
        road.n_fwd = road.n_bwd = 1
        road.median_m = 0.0
        roads.append(road)
    return [NodeSpec(np.zeros(2), "roundabout")], roads


def _bend(rng, cfg):
    """One long road with gentle S-bends; an expressway (45-65 mph) half of the time, bending less."""
    cls = str(rng.choice(["expressway", "arterial", "collector", "local"], p=[0.5, 0.25, 0.15, 0.1]))
    fast = cls == "expressway"
    length = float(rng.uniform(*cfg.bend_length_m))
    n = 60
    x = np.linspace(-length / 2, length / 2, n)
    amp = float(rng.uniform(3.0, 20.0) if fast else rng.uniform(5.0, 45.0)) * float(rng.choice([-1.0, 1.0]))
    waves = float(rng.uniform(0.5, 1.0) if fast else rng.uniform(0.5, 1.5))
    y = amp * np.sin(np.pi * waves * (x - x[0]) / length)
    return [], [sample_road(rng, cfg, resample(np.column_stack([x, y]), 2.0), -1, -1, cls)]
