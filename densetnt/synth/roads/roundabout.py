"""Single-lane roundabouts: a counter-clockwise ring cut into segments at every entry and exit."""

from __future__ import annotations

import numpy as np

from densetnt.synth.config import MapConfig
from densetnt.synth.roads.geometry import arc, hermite, resample, unit
from densetnt.synth.roads.junctions import Arm
from densetnt.synth.roads.network import CONTROL_NONE, CONTROL_YIELD, RoadNetwork
from densetnt.synth.roads.roads import RoadEnd

RING_PRIORITY, ENTRY_PRIORITY = 9, 0


def size_roundabout(rng: np.random.Generator, cfg: MapConfig, arms: list[Arm], radius_m: float) -> None:
    for arm in arms:
        half = max(arm.left_edge_m, -arm.right_edge_m)
        arm.r_box = radius_m + 3.0 + half * 0.8
        arm.crosswalk = rng.random() < cfg.p_crosswalk * 0.7
        arm.crosswalk_width_m = float(rng.uniform(*cfg.crosswalk_width_m))
        arm.r_cw = arm.r_box + 2.0 + arm.crosswalk_width_m / 2
        arm.r_stop = arm.r_cw + arm.crosswalk_width_m / 2 + 1.0


def build_roundabout(
    net: RoadNetwork,
    cfg: MapConfig,
    node: int,
    center: np.ndarray,
    arms: list[Arm],
    ends: list[RoadEnd],
    radius_m: float,
    lane_width_m: float,
) -> None:
    """Ring lanes, entry and exit connectors, the central island, outer curbs and walkways."""
    delta = [float(np.clip((lane_width_m + 3.0) / radius_m, 0.15, 0.5)) for _ in arms]
    points = []  # (angle, kind, arm)
    for k, arm in enumerate(arms):
        points.append((arm.angle - delta[k], "exit", k))
        points.append((arm.angle + delta[k], "entry", k))
    points.sort(key=lambda p: p[0] % (2 * np.pi))
    angles = [p[0] % (2 * np.pi) for p in points]
    ring: list[int] = []
    for i in range(len(points)):
        a0, a1 = angles[i], angles[(i + 1) % len(points)] + (2 * np.pi if i == len(points) - 1 else 0.0)
        pts = arc(center, radius_m, a0, a1, cfg.point_spacing_m)
        speed = float(np.sqrt(2.5 * radius_m))
        lane = net.add_lane(pts, lane_width_m, speed, is_intersection=False, node=node, priority=RING_PRIORITY)
        ring.append(lane.index)
    for i in range(len(ring)):
        net.link(ring[i], ring[(i + 1) % len(ring)])
    for i, (angle, kind, k) in enumerate(points):
        end = ends[k]
        p_ring = center + radius_m * unit(angle)
        h_ring = angle + np.pi / 2
        if kind == "entry" and end.incoming:
            src = net.lanes[end.incoming[-1]]
            pts = resample(
                hermite(src.centerline[-1], end.heading_out + np.pi, p_ring, h_ring, 20), cfg.point_spacing_m
            )
            c = net.add_lane(
                pts,
                src.width_m,
                min(src.speed_limit_mps, 9.0),
                is_intersection=True,
                node=node,
                turn="entry",
                control=CONTROL_YIELD,
                priority=ENTRY_PRIORITY,
            )
            net.link(src.index, c.index)
            net.link(c.index, ring[i])
        if kind == "exit" and end.outgoing:
            dst = net.lanes[end.outgoing[-1]]
            pts = resample(hermite(p_ring, h_ring, dst.centerline[0], end.heading_out, 20), cfg.point_spacing_m)
            c = net.add_lane(
                pts,
                dst.width_m,
                min(dst.speed_limit_mps, 9.0),
                is_intersection=True,
                node=node,
                turn="exit",
                control=CONTROL_NONE,
                priority=RING_PRIORITY,
            )
            net.link(ring[(i - 1) % len(ring)], c.index)
            net.link(c.index, dst.index)
    _edges_and_walks(net, center, arms, ends, radius_m, lane_width_m)


def _edges_and_walks(
    net: RoadNetwork, center: np.ndarray, arms: list[Arm], ends: list[RoadEnd], radius_m: float, lane_width_m: float
) -> None:
    island = arc(center, radius_m - lane_width_m / 2 - 0.5, 0.0, 2 * np.pi, 1.0)
    net.add_polyline("edge", island, "road_edge_median")
    outer = radius_m + lane_width_m / 2 + 1.0
    n = len(arms)
    for i in range(n):
        j = (i + 1) % n
        ei, ej = ends[i], ends[j]
        a0 = arms[i].angle + np.arctan2(ei.left_edge_m, outer)
        a1 = arms[j].angle + np.arctan2(ej.right_edge_m, outer)
        a1 = a0 + (a1 - a0) % (2 * np.pi)
        ring_part = arc(center, outer, a0, a1, 1.0)
        curb = np.concatenate([ei.lateral(ei.left_edge_m)[None], ring_part, ej.lateral(ej.right_edge_m)[None]])
        net.add_polyline("edge", curb, "road_edge_boundary")
        walk_r = outer + 3.0
        w0 = ei.lateral(ei.left_walk_m, arms[i].r_stop - arms[i].r_cw)
        w1 = ej.lateral(ej.right_walk_m, arms[j].r_stop - arms[j].r_cw)
        b0 = arms[i].angle + np.arctan2(ei.left_walk_m, walk_r)
        b1 = b0 + (arms[j].angle + np.arctan2(ej.right_walk_m, walk_r) - b0) % (2 * np.pi)
        mid = arc(center, walk_r, b0, b1, 1.0)
        net.add_walkway(np.stack([ei.lateral(ei.left_walk_m), w0]))
        net.add_walkway(resample(np.concatenate([w0[None], mid[1:-1], w1[None]]), 1.0))
        net.add_walkway(np.stack([w1, ej.lateral(ej.right_walk_m)]))
    for arm, end in zip(arms, ends):
        if not arm.crosswalk:
            continue
        back, half = arm.r_stop - arm.r_cw, arm.crosswalk_width_m / 2
        r, l = end.lateral(end.right_edge_m, back), end.lateral(end.left_edge_m, back)
        u = unit(end.heading_out)
        index = net.add_polygon("crosswalk", np.array([r - half * u, r + half * u, l + half * u, l - half * u]))
        walk = np.stack([end.lateral(end.right_walk_m, back), end.lateral(end.left_walk_m, back)])
        net.add_walkway(resample(walk, 1.0), crosswalk=index, node=-1, arm_group=-1)
