"""Where junction lanes cross or merge, and where lanes cross pedestrian crossings."""

from __future__ import annotations

import numpy as np

from densetnt.synth.roads.geometry import arc_length, resample
from densetnt.synth.roads.network import Crossing, RoadNetwork

COARSE_M = 2.5


def junction_conflicts(net: RoadNetwork) -> list[tuple[int, int, float, float]]:
    """(lane a, lane b, s on a, s on b) for every ordered pair of junction lanes that cross or merge.

    Lanes fed by the same lane never conflict (they diverge); lanes with a common successor merge at
    their ends. Crossing points come from polylines resampled every ``COARSE_M`` metres.
    """
    by_node: dict[int, list[int]] = {}
    for lane in net.lanes:
        if lane.node >= 0 and lane.type == "vehicle":
            by_node.setdefault(lane.node, []).append(lane.index)
    out: list[tuple[int, int, float, float]] = []
    for lanes in by_node.values():
        out.extend(_node_conflicts(net, lanes))
    return out


def _node_conflicts(net: RoadNetwork, lanes: list[int]) -> list[tuple[int, int, float, float]]:
    polys = [resample(net.lanes[i].centerline, COARSE_M) for i in lanes]
    owner = np.concatenate([np.full(len(p) - 1, k) for k, p in enumerate(polys)])
    p0 = np.concatenate([p[:-1] for p in polys])
    d = np.concatenate([np.diff(p, axis=0) for p in polys])
    s0 = np.concatenate([arc_length(p)[:-1] for p in polys])
    seg_len = np.hypot(d[:, 0], d[:, 1])
    rxs = d[:, None, 0] * d[None, :, 1] - d[:, None, 1] * d[None, :, 0]
    qp = p0[None, :, :] - p0[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[..., 0] * d[None, :, 1] - qp[..., 1] * d[None, :, 0]) / rxs
        u = (qp[..., 0] * d[:, None, 1] - qp[..., 1] * d[:, None, 0]) / rxs
    hit = (np.abs(rxs) > 1e-9) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1) & (owner[:, None] < owner[None, :])
    best: dict[tuple[int, int], tuple[float, float]] = {}
    for i, j in zip(*np.nonzero(hit)):
        a, b = int(owner[i]), int(owner[j])
        la, lb = net.lanes[lanes[a]], net.lanes[lanes[b]]
        if set(la.predecessors) & set(lb.predecessors) or set(la.successors) & set(lb.successors):
            continue
        sa, sb = s0[i] + t[i, j] * seg_len[i], s0[j] + u[i, j] * seg_len[j]
        if (a, b) not in best or sa < best[(a, b)][0]:
            best[(a, b)] = (float(sa), float(sb))
    out = []
    for (a, b), (sa, sb) in best.items():
        out += [(lanes[a], lanes[b], sa, sb), (lanes[b], lanes[a], sb, sa)]
    for x in range(len(lanes)):
        for y in range(len(lanes)):
            la, lb = net.lanes[lanes[x]], net.lanes[lanes[y]]
            if x != y and set(la.successors) & set(lb.successors) and not set(la.predecessors) & set(lb.predecessors):
                out.append((la.index, lb.index, la.length_m, lb.length_m))
    return out


def crosswalk_crossings(net: RoadNetwork) -> list[Crossing]:
    """Every place a vehicle or bike lane crosses a walkway that lies on a crosswalk or across a road."""
    out: list[Crossing] = []
    if not net.lanes:
        return out
    lo = np.array([lane.centerline.min(axis=0) for lane in net.lanes])
    hi = np.array([lane.centerline.max(axis=0) for lane in net.lanes])
    for walk in net.walkways:
        if walk.crosswalk < 0:
            continue
        a, b = walk.points[0], walk.points[-1]
        box_lo, box_hi = np.minimum(a, b) - 1.0, np.maximum(a, b) + 1.0
        near = np.flatnonzero(np.all(lo <= box_hi, axis=1) & np.all(hi >= box_lo, axis=1))
        for k in near:
            hit = segment_crossing(net.lanes[k].centerline, net.lanes[k].s_cum, a, b)
            if hit is not None:
                out.append(Crossing(int(k), hit[0], hit[1], walk.crosswalk))
    return out


def segment_crossing(line: np.ndarray, s_cum: np.ndarray, a: np.ndarray, b: np.ndarray):
    """(arc length along ``line``, point) where polyline ``line`` first crosses segment a-b, or None."""
    ab = b - a
    side = ab[0] * (line[:, 1] - a[1]) - ab[1] * (line[:, 0] - a[0])
    change = np.flatnonzero(np.sign(side[:-1]) * np.sign(side[1:]) < 0)
    for i in change:
        f = side[i] / (side[i] - side[i + 1])
        p = line[i] + f * (line[i + 1] - line[i])
        t = float(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-12))
        if 0.0 <= t <= 1.0:
            return float(s_cum[i] + f * (s_cum[i + 1] - s_cum[i])), p
    return None
