"""Junctions: size from the arms' widths, connector lanes for every movement, curbs, crosswalks, control.

Arms are the road ends meeting at a node, sorted counter-clockwise by their outward angle. Traffic drives
on the right, so in an arm's outward frame incoming lanes lie to the left of its axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt.synth.config import MapConfig
from densetnt.synth.roads.geometry import hermite, resample, unit, wrap
from densetnt.synth.roads.layouts import CLASS_RANK
from densetnt.synth.roads.network import CONTROL_NONE, CONTROL_SIGNAL, CONTROL_STOP, CONTROL_YIELD, RoadNetwork
from densetnt.synth.roads.roads import RoadEnd
from densetnt.synth.traffic.signals import make_plan
from densetnt_rt.scene import StopSign

PRIORITY = {"straight": 3, "right": 2, "left": 1, "uturn": 0}


@dataclass
class Arm:
    """A road end at a node, before the road is built: outward angle, curb offsets (outward frame)."""

    road: int
    at_b: bool
    angle: float
    left_edge_m: float
    right_edge_m: float
    road_class: str
    r_box: float = 0.0
    r_cw: float = 0.0
    r_stop: float = 0.0
    crosswalk: bool = False
    crosswalk_width_m: float = 3.0
    major: bool = True
    group: int = 0


def size_arms(rng: np.random.Generator, cfg: MapConfig, arms: list[Arm], signal: bool) -> None:
    """Set each arm's junction-box radius, crosswalk and stop-line distances (m from the node centre)."""
    n = len(arms)
    need = np.zeros(n)
    for i in range(n):
        j = (i + 1) % n
        alpha = (arms[j].angle - arms[i].angle) % (2 * np.pi)
        if not 0.25 < alpha < 2.6:
            continue
        ui, uj = unit(arms[i].angle), unit(arms[j].angle)
        ni, nj = np.array([-ui[1], ui[0]]), np.array([-uj[1], uj[0]])
        rhs = arms[j].right_edge_m * nj - arms[i].left_edge_m * ni
        t = np.linalg.solve(np.column_stack([ui, -uj]), rhs)
        need[i] = max(need[i], t[0])
        need[j] = max(need[j], t[1])
    corner = float(rng.uniform(*cfg.corner_radius_m))
    p_cw = min(1.0, cfg.p_crosswalk * (1.2 if signal else 0.8))
    with_cw = rng.random() < p_cw
    for i, arm in enumerate(arms):
        arm.r_box = float(np.clip(need[i], 3.0, 45.0) + corner)
        arm.crosswalk = with_cw and rng.random() < 0.9
        arm.crosswalk_width_m = float(rng.uniform(*cfg.crosswalk_width_m))
        arm.r_stop = arm.r_box + (arm.crosswalk_width_m + float(rng.uniform(0.8, 2.0)) if arm.crosswalk else 0.8)
        arm.r_cw = arm.r_box + arm.crosswalk_width_m / 2 if arm.crosswalk else arm.r_stop


def choose_control(rng: np.random.Generator, arms: list[Arm]) -> str:
    """'signal', 'all_stop', 'minor_stop' or 'none'; marks the major arms (the two of highest class)."""
    ranks = sorted((CLASS_RANK[a.road_class] for a in arms), reverse=True)
    pairs = [(i, j) for i in range(len(arms)) for j in range(i + 1, len(arms))]
    # the major road: the pair of arms of highest class, the most nearly opposite among equals
    i, j = max(
        pairs,
        key=lambda p: (
            CLASS_RANK[arms[p[0]].road_class] + CLASS_RANK[arms[p[1]].road_class],
            abs(wrap(arms[p[0]].angle - arms[p[1]].angle)),
        ),
    )
    for k, arm in enumerate(arms):
        arm.major = k in (i, j)
    top, low = ranks[0], ranks[-1]
    if top == 3:
        p = {"signal": 0.85 if low >= 2 else 0.55, "minor_stop": 0.4, "all_stop": 0.05}
    elif top == 2:
        p = (
            {"signal": 0.4, "all_stop": 0.12, "minor_stop": 0.48}
            if low == 2
            else {"signal": 0.15, "all_stop": 0.1, "minor_stop": 0.75}
        )
    else:
        p = {"all_stop": 0.3, "minor_stop": 0.35, "none": 0.35}
    names = list(p)
    w = np.array([p[k] for k in names])
    return names[int(rng.choice(len(names), p=w / w.sum()))]


def signal_groups(arms: list[Arm]) -> int:
    """Assign phase groups: roughly opposite arms share one. Returns the number of groups."""
    n = len(arms)
    if n == 4:
        for i, arm in enumerate(arms):
            arm.group = i % 2
        return 2
    if n == 3:
        best = min(
            ((i, j) for i in range(3) for j in range(i + 1, 3)),
            key=lambda ij: abs(abs(wrap(arms[ij[0]].angle - arms[ij[1]].angle)) - np.pi),
        )
        for i, arm in enumerate(arms):
            arm.group = 0 if i in best else 1
        return 2
    for i, arm in enumerate(arms):
        arm.group = i
    return n


def turn_of(arm_in: Arm, arm_out: Arm, same: bool) -> str:
    if same:
        return "uturn"
    delta = float(wrap(arm_out.angle - (arm_in.angle + np.pi)))
    if abs(delta) < 0.6:
        return "straight"
    if abs(delta) > 2.6:
        return ""
    return "left" if delta > 0 else "right"


def lane_pairs(end_in: RoadEnd, end_out: RoadEnd, turn: str) -> list[tuple[int, int]]:
    """(incoming lane, outgoing lane) pairs of one movement."""
    inc, out = end_in.incoming, end_out.outgoing
    if not inc or not out or not turn:
        return []
    regular = inc[1:] if end_in.has_pocket else inc
    if turn == "straight":
        return [(lane, out[min(k, len(out) - 1)]) for k, lane in enumerate(regular)]
    if turn in ("left", "uturn"):
        return [(inc[0], out[0])]
    return [(regular[-1], out[-1])]


def connector_points(p0: np.ndarray, h0: float, p1: np.ndarray, h1: float, uturn: bool, spacing_m: float) -> np.ndarray:
    """(P, 2) centreline through the junction from an incoming lane's end to an outgoing lane's start."""
    chord = float(np.hypot(*(p1 - p0)))
    if not uturn:
        return resample(hermite(p0, h0, p1, h1, max(6, int(chord / 0.5))), spacing_m)
    radius = max(chord / 2, 5.5)
    apex = (p0 + p1) / 2 + (radius + 1.0) * unit(h0)
    first = hermite(p0, h0, apex, h0 + np.pi / 2, 24)
    second = hermite(apex, h0 + np.pi / 2, p1, h1, 24)
    return resample(np.concatenate([first, second[1:]]), spacing_m)


def build_junction(
    net: RoadNetwork,
    rng: np.random.Generator,
    cfg: MapConfig,
    node: int,
    arms: list[Arm],
    ends: list[RoadEnd],
    control: str,
    p_uturn: float,
) -> None:
    """Connectors, curbs, crosswalks, walkways, stop signs and the signal plan of one junction."""
    groups = signal_groups(arms) if control == "signal" else 0
    for i, (arm_i, end_i) in enumerate(zip(arms, ends)):
        allow_u = end_i.has_pocket and rng.random() < p_uturn
        for j, (arm_j, end_j) in enumerate(zip(arms, ends)):
            turn = turn_of(arm_i, arm_j, i == j)
            if turn == "uturn" and not allow_u:
                continue
            for a, b in lane_pairs(end_i, end_j, turn):
                _connector(net, cfg, node, a, b, turn, arm_i, control)
            if turn in ("straight", "right") and end_i.bike_in >= 0 and end_j.bike_out >= 0:
                _connector(net, cfg, node, end_i.bike_in, end_j.bike_out, turn, arm_i, control)
    _curbs_and_walks(net, arms, ends, node)
    if control in ("all_stop", "minor_stop"):
        for arm, end in zip(arms, ends):
            if end.incoming and (control == "all_stop" or not arm.major):
                pos = end.lateral(end.left_edge_m + 0.6)
                ids = tuple(net.lanes[k].id for k in end.incoming)
                net.stop_signs.append(StopSign(net.new_id(), pos, ids))
    if groups:
        protected = [
            any(e.has_pocket for a, e in zip(arms, ends) if a.group == g) and rng.random() < 0.55 for g in range(groups)
        ]
        major = [any(a.major for a in arms if a.group == g) for g in range(groups)]
        net.signal_plans[node] = make_plan(rng, groups, protected, major)


def _connector(net: RoadNetwork, cfg: MapConfig, node: int, a: int, b: int, turn: str, arm: Arm, control: str) -> None:
    la, lb = net.lanes[a], net.lanes[b]
    pa, pb = la.centerline, lb.centerline
    h0 = float(np.arctan2(*(pa[-1] - pa[-2])[::-1]))
    h1 = float(np.arctan2(*(pb[1] - pb[0])[::-1]))
    pts = connector_points(pa[-1], h0, pb[0], h1, turn == "uturn", cfg.point_spacing_m)
    pts[0], pts[-1] = pa[-1], pb[0]
    kind, prio = _control(control, arm, turn)
    lane = net.add_lane(
        pts,
        (la.width_m + lb.width_m) / 2,
        min(la.speed_limit_mps, lb.speed_limit_mps),
        type=la.type,
        is_intersection=True,
        turn=turn,
        node=node,
        control=kind,
        priority=prio,
        signal_group=arm.group if control == "signal" else -1,
    )
    net.link(a, lane.index)
    net.link(lane.index, b)


def _control(control: str, arm: Arm, turn: str) -> tuple[int, int]:
    prio = PRIORITY[turn]
    if control == "signal":
        return CONTROL_SIGNAL, prio
    if control == "all_stop":
        return CONTROL_STOP, 1
    if arm.major:
        return (CONTROL_YIELD if turn in ("left", "uturn") else CONTROL_NONE), prio + 4
    return (CONTROL_STOP if control == "minor_stop" else CONTROL_YIELD), prio


def _curbs_and_walks(net: RoadNetwork, arms: list[Arm], ends: list[RoadEnd], node: int) -> None:
    n = len(arms)
    for i in range(n):
        j = (i + 1) % n
        ai, aj, ei, ej = arms[i], arms[j], ends[i], ends[j]
        back_i, back_j = ai.r_stop - ai.r_box, aj.r_stop - aj.r_box
        p0, p1 = ei.lateral(ei.left_edge_m, back_i), ej.lateral(ej.right_edge_m, back_j)
        curve = hermite(p0, ei.heading_out + np.pi, p1, ej.heading_out, 16)
        curb = np.concatenate([ei.lateral(ei.left_edge_m)[None], curve, ej.lateral(ej.right_edge_m)[None]])
        net.add_polyline("edge", resample(curb, 1.0), "road_edge_boundary")
        w0 = ei.lateral(ei.left_walk_m, ai.r_stop - ai.r_cw)
        w1 = ej.lateral(ej.right_walk_m, aj.r_stop - aj.r_cw)
        net.add_walkway(np.stack([ei.lateral(ei.left_walk_m), w0]))
        net.add_walkway(resample(hermite(w0, ei.heading_out + np.pi, w1, ej.heading_out, 16), 1.0))
        net.add_walkway(np.stack([w1, ej.lateral(ej.right_walk_m)]))
    for arm, end in zip(arms, ends):
        if not arm.crosswalk:
            continue
        back = arm.r_stop - arm.r_cw
        half = arm.crosswalk_width_m / 2
        r, l = end.lateral(end.right_edge_m, back), end.lateral(end.left_edge_m, back)
        u = unit(end.heading_out)
        index = net.add_polygon("crosswalk", np.array([r - half * u, r + half * u, l + half * u, l - half * u]))
        walk = np.stack([end.lateral(end.right_walk_m, back), end.lateral(end.left_walk_m, back)])
        net.add_walkway(resample(walk, 1.0), crosswalk=index, node=node, arm_group=arm.group)
