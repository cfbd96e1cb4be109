"""Assemble a road network from a layout: size junctions, trim roads to stop lines, build everything."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt.synth.config import MapConfig
from densetnt.synth.roads.conflicts import crosswalk_crossings, junction_conflicts
from densetnt.synth.roads.geometry import arc_length, headings, resample, wrap
from densetnt.synth.roads.junctions import Arm, build_junction, choose_control, size_arms, turn_of
from densetnt.synth.roads.layouts import Layout, RoadSpec, make_layout
from densetnt.synth.roads.network import RoadNetwork
from densetnt.synth.roads.roads import RoadEnd, build_road, cross_section
from densetnt.synth.roads.roundabout import build_roundabout, size_roundabout


@dataclass
class World:
    """A built network plus the facts the simulation needs (junction conflicts, control per node)."""

    net: RoadNetwork
    layout: Layout
    conflicts: list[tuple[int, int, float, float]]
    controls: dict[int, str]


def build_world(rng: np.random.Generator, cfg: MapConfig) -> World:
    layout = make_layout(rng, cfg)
    net = RoadNetwork(next_id=int(rng.integers(100, 90000)))
    arms = _arms(layout)
    controls: dict[int, str] = {}
    radii: dict[int, float] = {}
    for n, node in enumerate(layout.nodes):
        if node.kind == "roundabout":
            radii[n] = float(rng.uniform(*cfg.roundabout_radius_m))
            size_roundabout(rng, cfg, arms[n], radii[n])
            controls[n] = "roundabout"
        else:
            controls[n] = choose_control(rng, arms[n])
            size_arms(rng, cfg, arms[n], controls[n] == "signal")
    stop = {(a.road, a.at_b): a.r_stop for node_arms in arms.values() for a in node_arms}
    ends: dict[tuple[int, bool], RoadEnd] = {}
    for r, spec in enumerate(layout.roads):
        ref = _trim(spec.path, stop.get((r, False), 0.0), stop.get((r, True), 0.0), cfg.point_spacing_m)
        pocket_b = _pocket(rng, cfg, spec, arms, r, True, controls, ref)
        pocket_a = _pocket(rng, cfg, spec, arms, r, False, controls, ref)
        end_a, end_b = build_road(net, rng, cfg, spec, r, ref, pocket_b, pocket_a)
        ends[(r, False)], ends[(r, True)] = end_a, end_b
    for n, node in enumerate(layout.nodes):
        node_ends = [ends[(a.road, a.at_b)] for a in arms[n]]
        net.node_centers.append(node.center)
        if node.kind == "roundabout":
            width = min(layout.roads[arms[n][0].road].lane_width_m + 0.4, cfg.lane_width_m[1])
            build_roundabout(net, cfg, n, node.center, arms[n], node_ends, radii[n], width)
        else:
            build_junction(net, rng, cfg, n, arms[n], node_ends, controls[n], p_uturn=0.4)
    net.crossings = crosswalk_crossings(net)
    net.parking = _clear_of_lanes(net)
    return World(net, layout, junction_conflicts(net), controls)


def _arms(layout: Layout) -> dict[int, list[Arm]]:
    arms: dict[int, list[Arm]] = {n: [] for n in range(len(layout.nodes))}
    for r, spec in enumerate(layout.roads):
        xs = cross_section(spec)
        h = headings(spec.path)
        if spec.node_a >= 0:
            arms[spec.node_a].append(Arm(r, False, float(h[0]), xs.edge_l, xs.edge_r, spec.road_class))
        if spec.node_b >= 0:
            arms[spec.node_b].append(Arm(r, True, float(wrap(h[-1] + np.pi)), -xs.edge_r, -xs.edge_l, spec.road_class))
    for n in arms:
        arms[n].sort(key=lambda a: a.angle % (2 * np.pi))
    return arms


def _trim(path: np.ndarray, start_m: float, end_m: float, spacing_m: float) -> np.ndarray:
    s = arc_length(path)
    lo, hi = start_m, s[-1] - end_m
    if hi - lo < 20.0:
        mid = (lo + hi) / 2
        lo, hi = mid - 10.0, mid + 10.0
    t = np.linspace(lo, hi, max(2, int(round((hi - lo) / spacing_m)) + 1))
    return resample(np.column_stack([np.interp(t, s, path[:, 0]), np.interp(t, s, path[:, 1])]), spacing_m)


def _pocket(
    rng: np.random.Generator,
    cfg: MapConfig,
    spec: RoadSpec,
    arms: dict[int, list[Arm]],
    road: int,
    at_b: bool,
    controls: dict[int, str],
    ref: np.ndarray,
) -> float:
    """Length of the left-turn pocket of the lanes arriving at end b (at_b) or end a, 0 for none."""
    node = spec.node_b if at_b else spec.node_a
    arriving = spec.n_fwd if at_b else spec.n_bwd
    if node < 0 or controls[node] == "roundabout" or spec.median_m <= 0 or arriving == 0:
        return 0.0
    node_arms = arms[node]
    me = next(a for a in node_arms if a.road == road and a.at_b == at_b)
    if not any(turn_of(me, other, False) == "left" for other in node_arms if other is not me):
        return 0.0
    length = len(ref) - 1
    if rng.random() >= cfg.p_pocket or length < 50:
        return 0.0
    return float(min(rng.uniform(25.0, 55.0), (length - 20) / 2))


def _clear_of_lanes(net: RoadNetwork) -> list:
    """Parking spots that keep clear of every vehicle lane (lots can reach towards the next road) and of
    each other."""
    lanes = [ln.centerline for ln in net.lanes if ln.type == "vehicle"]
    if not net.parking or not lanes:
        return net.parking
    pts = np.array([p.position for p in net.parking])
    lane_pts = np.concatenate(lanes)  # about 1 m apart: the nearest point is within 0.5 m of the nearest segment
    near_lane = np.full(len(pts), np.inf)
    for chunk in range(0, len(lane_pts), 2048):
        part = lane_pts[chunk : chunk + 2048]
        d2 = (pts[:, None, 0] - part[None, :, 0]) ** 2 + (pts[:, None, 1] - part[None, :, 1]) ** 2
        near_lane = np.minimum(near_lane, np.sqrt(d2.min(axis=1)))
    apart = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1]) >= 2.6
    kept = np.zeros(len(pts), dtype=bool)
    for i, (spot, d) in enumerate(zip(net.parking, near_lane)):
        kept[i] = not (spot.in_driveway and d < 4.5) and bool(apart[i, kept].all())
    return [spot for spot, k in zip(net.parking, kept) if k]
