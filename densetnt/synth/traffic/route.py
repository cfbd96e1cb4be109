"""A route ready to drive: a planned lane sequence moved sideways like a human driver and resampled every
``ROUTE_DS_M``, with the lane tables the traffic simulation looks other agents up in."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt.synth.config import LateralConfig
from densetnt.synth.roads.network import RoadNetwork
from densetnt.synth.traffic.planning import RawRoute, RouteIndex

ROUTE_DS_M = 0.5
DIVERGE_M = 15.0


@dataclass
class Route:
    """A resampled route. xy: (M, 2); heading, curvature, limit_mps, lane_s: (M,); lane: (M,) int.

    Lane table: for each lane on the route, ``offset`` maps arc length on that lane to route arc length
    (route_s = offset + lane_s), valid for route_s in [lo, hi]. gates: (route_s, lane) of junction entries.
    lane2, lane2_s: (M,) during a lane change the lane also overlapped (-1 otherwise) and arc length on it.
    nearby: like the lane table, for lanes off the route whose agents are still ahead of us (merging, diverging).
    """

    xy: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray
    limit_mps: np.ndarray
    lane: np.ndarray
    lane_s: np.ndarray
    table: dict[int, tuple[float, float, float]]
    gates: list[tuple[float, int]]
    lane2: np.ndarray
    lane2_s: np.ndarray
    nearby: dict[int, tuple[float, float, float]]

    @property
    def length_m(self) -> float:
        return (len(self.xy) - 1) * ROUTE_DS_M


def lateral_profile(
    rng: np.random.Generator,
    s_raw: np.ndarray,
    junction: np.ndarray,
    head: np.ndarray,
    cfg: LateralConfig,
    scale: float = 1.0,
) -> np.ndarray:
    """(R,) sideways offset (m, left positive) per raw route point: a driver's bias, a slow wander along
    the road (three random sinusoids) and corner cutting towards the inside of turning junction lanes.

    s_raw: (R,) arc length; junction: (R,) bool point on a junction lane; head: (R,) unwrapped heading.
    """
    bias = float(np.clip(rng.normal(0.0, cfg.bias_m), -2 * cfg.bias_m, 2 * cfg.bias_m))
    lam = rng.uniform(1.0, 3.0, 3) * cfg.wander_length_m
    amp = cfg.wander_m * np.sqrt(2.0 / 3.0)
    out = bias + amp * np.sin(2 * np.pi * s_raw[:, None] / lam + rng.uniform(0, 2 * np.pi, 3)).sum(axis=1)
    cut = float(rng.uniform(*cfg.corner_cut_m))
    if cut > 0 and junction.any():
        edges = np.flatnonzero(np.diff(np.concatenate([[0], junction.astype(np.int8), [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            if b - a < 3:
                continue
            turn = head[b - 1] - head[a]
            u = (s_raw[a:b] - s_raw[a]) / max(s_raw[b - 1] - s_raw[a], 1e-6)
            out[a:b] += np.sign(turn) * cut * min(1.0, abs(turn) / (np.pi / 2)) * np.sin(np.pi * u) ** 2
    return out * scale


def _arc(pts: np.ndarray) -> np.ndarray:
    d = np.diff(pts, axis=0)
    out = np.empty(len(pts))
    out[0] = 0.0
    np.cumsum(np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2), out=out[1:])
    return out


def _headings(pts: np.ndarray, s_raw: np.ndarray) -> np.ndarray:
    """(R,) unwrapped heading at each point, interpolated between segment headings."""
    d = np.diff(pts, axis=0)
    seg = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return np.interp(s_raw, (s_raw[:-1] + s_raw[1:]) * 0.5, seg)


def build_route(
    ix: RouteIndex,
    raw: RawRoute,
    rng: np.random.Generator,
    cfg: LateralConfig,
    scale: float,
    right_offset_m: float = 0.0,
) -> Route:
    """Move a planned route sideways (see :func:`lateral_profile`) and resample it every ROUTE_DS_M."""
    s_raw = _arc(raw.points)
    head = _headings(raw.points, s_raw)
    off = lateral_profile(rng, s_raw, ix.is_junction[raw.lane], head, cfg, scale) - right_offset_m
    pts = raw.points + off[:, None] * np.column_stack([-np.sin(head), np.cos(head)])
    slope = np.diff(off) / np.maximum(np.diff(s_raw), 1e-6)
    head = head + np.arctan(np.concatenate([slope[:1], (slope[1:] + slope[:-1]) * 0.5, slope[-1:]]))
    s_raw = _arc(pts)
    s = np.arange(max(2, int(s_raw[-1] / ROUTE_DS_M) + 1)) * ROUTE_DS_M
    xy = np.column_stack([np.interp(s, s_raw, pts[:, 0]), np.interp(s, s_raw, pts[:, 1])])
    heading = np.interp(s, s_raw, head)
    win = 7
    padded = np.concatenate([np.full(win + 1, heading[0]), heading, np.full(win, heading[-1])])
    c = np.cumsum(padded)
    smooth = (c[2 * win + 1 :] - c[: -2 * win - 1]) / (2 * win + 1)
    curvature = np.diff(smooth, prepend=smooth[0]) / ROUTE_DS_M
    idx = np.minimum(np.searchsorted(s_raw, s, side="right") - 1, len(s_raw) - 1)
    lane = raw.lane[idx]
    lane_s = raw.lane_s[idx] + (s - s_raw[idx])
    lane2 = raw.lane2[idx]
    table, gates = _lane_table(ix.net, s, lane, lane_s, lane2)
    return Route(
        xy,
        heading,
        curvature,
        ix.limits[lane],
        lane,
        lane_s,
        table,
        gates,
        raw.lane2[idx],
        raw.lane2_s[idx] + (s - s_raw[idx]),
        _nearby_lanes(ix.net, table),
    )


def _lane_table(net: RoadNetwork, s: np.ndarray, lane: np.ndarray, lane_s: np.ndarray, lane2: np.ndarray):
    """Per lane on the route: (offset, lo, hi) (see :class:`Route`), and the junction entries (gates).

    A lane we change into counts from the start of the change (we look at its traffic while moving over).
    """
    change = np.flatnonzero(np.concatenate([[True], lane[1:] != lane[:-1]]))
    ends = np.concatenate([change[1:], [len(lane)]]) - 1
    table: dict[int, tuple[float, float, float]] = {}
    gates: list[tuple[float, int]] = []
    prev = -1
    for a, b in zip(change, ends):
        ln = int(lane[a])
        off = float(s[a] - lane_s[a])
        lo, hi = float(s[a]), float(s[b]) + ROUTE_DS_M
        if ln in table:
            lo = min(lo, table[ln][1])
            hi = max(hi, table[ln][2])
        table[ln] = (off, lo, hi)
        info = net.lanes[ln]
        if info.is_intersection and (prev < 0 or not net.lanes[prev].is_intersection):
            gates.append((float(s[a]), ln))
        prev = ln
    for ln in np.unique(lane2[lane2 >= 0]):
        if int(ln) in table:
            first = float(s[np.argmax(lane2 == ln)])
            off, lo, hi = table[int(ln)]
            table[int(ln)] = (off, min(lo, first), hi)
    return table, gates


def _nearby_lanes(
    net: RoadNetwork, table: dict[int, tuple[float, float, float]]
) -> dict[int, tuple[float, float, float]]:
    """Lanes off the route whose agents still count as ahead of us: the last stretch of lanes merging into
    the route, and the first DIVERGE_M of lanes branching off it (they overlap where they split)."""
    extra: dict[int, tuple[float, float, float]] = {}
    for ln, (off, _lo, _hi) in table.items():
        lane = net.lanes[ln]
        for p in lane.predecessors:
            if p not in table and len(lane.predecessors) > 1:
                length = net.lanes[p].length_m
                extra[p] = (off - length, off - length, off)
            if p in table:
                for sib in net.lanes[p].successors:
                    if sib not in table:
                        extra[sib] = (off, off, off + min(DIVERGE_M, net.lanes[sib].length_m))
    return extra


OFF_LANE = -1  # Route.lane of a sample on no lane (a driveway, a parking spot): nobody follows it there


def _curve_at(curve: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A (P, 2) curve at arc lengths q (Q,): (Q, 2) points and (Q,) unwrapped tangent headings."""
    s = _arc(curve)
    d = np.gradient(curve, axis=0)
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return np.column_stack([np.interp(q, s, curve[:, 0]), np.interp(q, s, curve[:, 1])]), np.interp(q, s, ang)


def _continue_heading(h0: float, heading: np.ndarray) -> np.ndarray:
    """Headings unwrapped to continue smoothly from h0 (route headings are unwrapped along the route)."""
    return np.unwrap(np.concatenate([[h0], heading]))[1:]


def _curvature(heading: np.ndarray) -> np.ndarray:
    return np.gradient(heading) / ROUTE_DS_M if len(heading) > 1 else np.zeros(len(heading))


def leave_at(route: Route, k: int, curve: np.ndarray, limit_mps: float) -> Route:
    """``route`` up to sample k, then off the lanes along ``curve`` ((P, 2), starting at route.xy[k]).

    The off-lane samples have lane OFF_LANE and speed limit ``limit_mps``; lanes, gates and nearby lanes
    past sample k are dropped."""
    length = float(_arc(curve)[-1])
    xy, head = _curve_at(curve, np.arange(1, int(length / ROUTE_DS_M + 1e-9) + 1) * ROUTE_DS_M)  # first point left out
    head = _continue_heading(float(route.heading[k]), head)
    n, end_s = len(xy), k * ROUTE_DS_M
    heading = np.concatenate([route.heading[: k + 1], head])
    table = {ln: (off, lo, min(hi, end_s + ROUTE_DS_M)) for ln, (off, lo, hi) in route.table.items() if lo <= end_s}
    nearby = {ln: v for ln, v in route.nearby.items() if v[1] <= end_s}
    curv = np.concatenate([route.curvature[: k + 1], _curvature(heading[k:])[1:]])
    return Route(
        np.concatenate([route.xy[: k + 1], xy]),
        heading,
        curv,
        np.concatenate([route.limit_mps[: k + 1], np.full(n, limit_mps)]),
        np.concatenate([route.lane[: k + 1], np.full(n, OFF_LANE)]),
        np.concatenate([route.lane_s[: k + 1], np.zeros(n)]),
        table,
        [g for g in route.gates if g[0] <= end_s],
        np.concatenate([route.lane2[: k + 1], np.full(n, -1)]),
        np.concatenate([route.lane2_s[: k + 1], np.zeros(n)]),
        nearby,
    )


def join_from(route: Route, curve: np.ndarray, limit_mps: float, lane_s_start: float) -> Route:
    """``curve`` ((P, 2), from off the lanes to route.xy[0]) followed by ``route``; the curve is resampled to a
    whole number of route steps and everything on the route moves along by that length. On the curve the
    vehicle already counts as on the route's first lane, from arc length ``lane_s_start`` there (beside the
    spot) to the joining point, so the traffic it pulls out into sees it."""
    length = float(_arc(curve)[-1])
    n = max(1, int(round(length / ROUTE_DS_M)))
    xy, head = _curve_at(curve, np.linspace(0.0, length, n + 1)[:-1])  # last point left out: route.xy[0]
    head = _continue_heading(float(route.heading[0]), head[::-1])[::-1]
    shift = n * ROUTE_DS_M
    heading = np.concatenate([head, route.heading])
    moved = {ln: (off + shift, lo + shift, hi + shift) for ln, (off, lo, hi) in route.table.items()}
    first = int(route.lane[0])
    moved[first] = (moved[first][0], 0.0, moved[first][2])
    lane_s = np.linspace(lane_s_start, float(route.lane_s[0]), n, endpoint=False)
    nearby = {ln: (off + shift, lo + shift, hi + shift) for ln, (off, lo, hi) in route.nearby.items()}
    curv = np.concatenate([_curvature(heading[: n + 1])[:-1], route.curvature])
    return Route(
        np.concatenate([xy, route.xy]),
        heading,
        curv,
        np.concatenate([np.full(n, limit_mps), route.limit_mps]),
        np.concatenate([np.full(n, first), route.lane]),
        np.concatenate([lane_s, route.lane_s]),
        moved,
        [(gs + shift, gl) for gs, gl in route.gates],
        np.concatenate([np.full(n, -1), route.lane2]),
        np.concatenate([np.zeros(n), route.lane2_s]),
        nearby,
    )
