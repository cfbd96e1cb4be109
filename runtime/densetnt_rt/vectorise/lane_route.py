"""How each map segment relates to a target's own lane over the lane graph (``VectoriserConfig.lane_route``).

A scene model's map features see 50 m of map; a goal cell 100 m ahead is then scored with nothing that says
whether the target's lane leads to it (docs/decisions.md, "The scene model's far misses"). The map says so:
lanes carry successors (Waymo ``exit_lanes``, Argoverse 2 ``successors``, the synthetic world's links). Per
target, the lanes it is on (and their left and right neighbours, a lane change away) start a shortest-path
search along successors; a lane segment reachable that way gets its distance along the route.

Per segment, ``NUM_ROUTE_FEATURES`` float32 columns:

| index | meaning |
|---|---|
| 0 | reachable: the segment's lane lies on a route from the target's lanes (not behind it on them) |
| 1 | route distance to the segment's centre / ``ROUTE_SCALE_M``, clipped to [-0.1, MAX_ROUTE_M / scale] |
| 2 | lanes entered on the way (successor steps) / 4, clipped to 2 |
| 3 | the route starts on a neighbour of the target's lane (a lane change) |
| 4 | the lane graph has links at all (given, or inferred from the geometry): without them only the target's own lanes are reachable, and unreachable says little |

Everything else (agents, road edges, lines, crosswalks, unreachable lanes) has zeros in columns 0-3.
"""

from __future__ import annotations

import heapq
from typing import TYPE_CHECKING, Final

import numpy as np

from densetnt_rt.scene.model import Scene
from densetnt_rt.vectorise.frame import TargetFrame

if TYPE_CHECKING:
    from densetnt_rt.vectorise.prepared import PreparedScene

NUM_ROUTE_FEATURES: Final = 5
ROUTE_SCALE_M: Final = 100.0
MAX_ROUTE_M: Final = 300.0  # beyond 8 s at 35 m/s
ON_LANE_M: Final = 2.0  # a lane whose centreline passes this close is one the target is on
NEAREST_LANE_M: Final = 6.0  # else the nearest lane this close, if any
MAX_HEADING_RAD: Final = np.pi / 3  # and heading within this of the target's
BEHIND_M: Final = 5.0  # a segment this far behind the target on its own lane is still on the route


def lane_graph(scene: Scene) -> tuple[tuple[tuple[int, ...], ...], tuple[tuple[int, ...], ...], bool]:
    """Successor and neighbour (left + right) lane indices of every lane of ``scene.map`` (links to lanes not in
    the map dropped), and whether any lane has a successor. A map without any link (a converter that lost them,
    as waymo_gd's did) gets its successors from the geometry (:func:`inferred_successors`, which finds the given
    links of the Waymo, Argoverse 2 and synthetic maps with recall 1.0, precision 0.98-1.0) and no neighbours."""
    lanes = scene.map.lanes
    index = {lane.id: i for i, lane in enumerate(lanes)}
    if not any(lane.successors or lane.predecessors for lane in lanes):
        succ = inferred_successors(lanes)
        return succ, tuple(() for _ in lanes), any(succ)
    succ = tuple(tuple(index[s] for s in lane.successors if s in index) for lane in lanes)
    side = tuple(tuple(index[s] for s in (*lane.left_neighbors, *lane.right_neighbors) if s in index) for lane in lanes)
    return succ, side, any(succ)


LINK_M = 1.5  # a lane starting this close to where another ends, and
LINK_HEADING_RAD = np.pi / 4  # heading within this of it, continues it


def inferred_successors(lanes) -> tuple[tuple[int, ...], ...]:
    """Per lane, the lanes that start within ``LINK_M`` of its end heading within ``LINK_HEADING_RAD`` of its
    end direction (what a map's successor links say, read from the centrelines)."""
    if not lanes:
        return ()
    end = np.array([l.centerline[-1] for l in lanes], dtype=np.float64)
    start = np.array([l.centerline[0] for l in lanes], dtype=np.float64)
    end_dir = np.array([-_direction(l.centerline[::-1]) for l in lanes])
    start_dir = np.array([_direction(l.centerline) for l in lanes])
    d = np.hypot(end[:, None, 0] - start[None, :, 0], end[:, None, 1] - start[None, :, 1])
    cos = end_dir @ start_dir.T
    link = (d <= LINK_M) & (cos >= np.cos(LINK_HEADING_RAD))
    np.fill_diagonal(link, False)
    return tuple(tuple(int(j) for j in np.flatnonzero(row)) for row in link)


def _direction(points: np.ndarray) -> np.ndarray:
    """(2,) unit direction of a polyline's start: from its first point to the first one 2 m or more away (its
    last if none)."""
    p = np.asarray(points, dtype=np.float64)
    far = np.flatnonzero(np.hypot(*(p - p[0]).T) >= 2.0)
    v = p[far[0] if len(far) else -1] - p[0]
    n = float(np.hypot(*v))
    return v / n if n > 0 else np.array([1.0, 0.0])


def _start_lanes(
    seg_points: np.ndarray, seg_mask: np.ndarray, seg_lane: np.ndarray, seg_arc_m: np.ndarray, pose: np.ndarray
) -> dict[int, float]:
    """{lane: arc length (m) of its point nearest the target} for the lanes the target is on: every lane segment
    with a real point within ``ON_LANE_M`` heading within ``MAX_HEADING_RAD``, else the nearest such within
    ``NEAREST_LANE_M``. seg_* as in :class:`~densetnt_rt.vectorise.prepared.PreparedScene`; pose (x, y, heading)."""
    lane_rows = np.flatnonzero(seg_lane >= 0)
    if len(lane_rows) == 0:
        return {}
    pts, mask = seg_points[lane_rows], seg_mask[lane_rows]
    d = np.hypot(pts[..., 0] - pose[0], pts[..., 1] - pose[1])
    d = np.where(mask, d, np.inf)
    j = d.argmin(1)
    dmin = d[np.arange(len(d)), j]
    q = pts.shape[1]
    idx = np.arange(q)
    first = np.where(mask, idx, q).min(1).clip(0, q - 1)
    last = np.where(mask, idx, -1).max(1).clip(0)
    r = np.arange(len(pts))
    vec = pts[r, last] - pts[r, first]
    diff = np.angle(np.exp(1j * (np.arctan2(vec[:, 1], vec[:, 0]) - pose[2])))
    ok = (np.abs(diff) <= MAX_HEADING_RAD) & (last > first) & (dmin <= NEAREST_LANE_M)
    near = ok & (dmin <= ON_LANE_M)
    if not near.any():
        if not ok.any():
            return {}
        near = np.zeros_like(ok)
        near[np.flatnonzero(ok)[dmin[ok].argmin()]] = True
    starts: dict[int, tuple[float, float]] = {}
    for k in np.flatnonzero(near):
        lane, arc = int(seg_lane[lane_rows[k]]), float(seg_arc_m[lane_rows[k], j[k]])
        if lane not in starts or dmin[k] < starts[lane][0]:
            starts[lane] = (float(dmin[k]), arc)
    return {lane: arc for lane, (_, arc) in starts.items()}


def _nearest_arc(seg_points, seg_mask, seg_lane, seg_arc_m, lane: int, xy: np.ndarray) -> float | None:
    """Arc length (m) of ``lane``'s prepared point nearest ``xy``; None if none of it was prepared."""
    rows = np.flatnonzero(seg_lane == lane)
    if len(rows) == 0:
        return None
    d = np.where(seg_mask[rows], np.hypot(*(seg_points[rows] - xy).transpose(2, 0, 1)), np.inf)
    r, c = np.unravel_index(int(d.argmin()), d.shape)
    return float(seg_arc_m[rows[r], c]) if np.isfinite(d[r, c]) else None


def route_offsets(
    succ, lane_length_m: np.ndarray, starts: dict[int, float], neighbour_starts: dict[int, float]
) -> dict[int, tuple[float, int, bool]]:
    """Shortest routes along successors: {lane: (offset_m, hops, lane_change)} with a point at arc length s of
    that lane ``offset_m + s`` along the route from the target (a start lane's offset is minus the target's arc
    length on it). ``starts`` / ``neighbour_starts``: {lane: the target's arc length on it}."""
    best: dict[int, tuple[float, int, bool]] = {}
    heap = [(-arc, 0, False, lane) for lane, arc in starts.items()]
    heap += [(-arc, 0, True, lane) for lane, arc in neighbour_starts.items() if lane not in starts]
    heapq.heapify(heap)
    while heap:
        off, hops, change, lane = heapq.heappop(heap)
        if lane in best:
            continue
        best[lane] = (off, hops, change)
        nxt = off + float(lane_length_m[lane])
        if nxt > MAX_ROUTE_M:
            continue
        for s in succ[lane]:
            if s not in best:
                heapq.heappush(heap, (nxt, hops + 1, change, s))
    return best


def target_routes(prepared: PreparedScene, frame: TargetFrame) -> dict[int, tuple[float, int, bool]]:
    """:func:`route_offsets` from the lanes of the target whose frame is ``frame`` (at its origin, along its
    heading) and their neighbours: empty when no lane passes near it."""
    (succ, side, _), seg_lane, seg_arc_m, lane_length_m = _lane_arrays(prepared)
    pose = np.array([frame.origin[0], frame.origin[1], frame.heading_rad])
    segs = (prepared.seg_points, prepared.seg_mask, seg_lane, seg_arc_m)
    starts = _start_lanes(*segs, pose)
    neighbours: dict[int, float] = {}
    for lane in starts:
        for n in side[lane]:
            if n not in starts and n not in neighbours:
                arc = _nearest_arc(*segs, n, pose[:2])
                if arc is not None:
                    neighbours[n] = arc
    return route_offsets(succ, lane_length_m, starts, neighbours)


def _lane_arrays(p: PreparedScene):
    """(lane_graph, seg_lane, seg_arc_m, lane_length_m) of a scene prepared with ``lane_route``."""
    if p.lane_graph is None or p.seg_lane is None or p.seg_arc_m is None or p.lane_length_m is None:
        raise ValueError("lane route features need a scene prepared with VectoriserConfig.lane_route")
    return p.lane_graph, p.seg_lane, p.seg_arc_m, p.lane_length_m


def lane_route_features(prepared: PreparedScene, frame: TargetFrame, keep: np.ndarray) -> np.ndarray:
    """(S_k, NUM_ROUTE_FEATURES) float32 (the module docstring's columns) of the segments ``keep`` ((S_k,) int64
    into ``prepared``'s segments) for the target whose frame is ``frame``."""
    best = target_routes(prepared, frame)
    (_, _, known), all_lanes, all_arcs, lane_length_m = _lane_arrays(prepared)
    n_lanes = len(lane_length_m)
    offset = np.full(n_lanes + 1, np.nan)  # the last entry: segments of no lane
    hops, change = np.zeros(n_lanes + 1), np.zeros(n_lanes + 1)
    for lane, (off, n, ch) in best.items():
        offset[lane], hops[lane], change[lane] = off, n, float(ch)
    seg_lane = all_lanes[keep]
    lanes = np.where(seg_lane >= 0, seg_lane, n_lanes)
    m = prepared.seg_mask[keep].astype(np.float64)
    d = offset[lanes] + (all_arcs[keep] * m).sum(1) / np.maximum(m.sum(1), 1.0)  # NaN: no route
    on = np.nan_to_num(d, nan=-np.inf) >= -BEHIND_M
    out = np.zeros((len(keep), NUM_ROUTE_FEATURES), dtype=np.float32)
    out[on, 0] = 1.0
    out[on, 1] = np.clip(d[on], -0.1 * ROUTE_SCALE_M, MAX_ROUTE_M) / ROUTE_SCALE_M
    out[on, 2] = np.minimum(hops[lanes[on]] / 4.0, 2.0)
    out[on, 3] = change[lanes[on]]
    out[:, 4] = float(known)
    return out
