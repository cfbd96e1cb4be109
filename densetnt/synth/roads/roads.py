"""One road between two junction stop lines: lane segments, markings, curbs, sidewalks, parking, driveways.

Lateral positions are measured in the road's reference frame, ``y`` positive to the left of the
reference direction (end a to end b). Forward lanes drive a -> b on the right, backward lanes b -> a.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from densetnt.synth.config import MapConfig
from densetnt.synth.roads.geometry import headings, left_normals, wrap
from densetnt.synth.roads.layouts import RoadSpec
from densetnt.synth.roads.network import ParkingSpot, RoadNetwork

POCKET, BIKE = -1, -2
BIKE_SPEED_MPS = 8.0


@dataclass
class RoadEnd:
    """One end of a road as a junction sees it, in the arm's outward frame (y positive to the left).

    incoming/outgoing: lane indices, innermost first (a turn pocket before slot 0).
    """

    road: int
    at_b: bool
    point: np.ndarray
    heading_out: float
    incoming: list[int] = field(default_factory=list)
    outgoing: list[int] = field(default_factory=list)
    bike_in: int = -1
    bike_out: int = -1
    has_pocket: bool = False
    left_edge_m: float = 0.0
    right_edge_m: float = 0.0
    left_walk_m: float = 0.0
    right_walk_m: float = 0.0
    road_class: str = "local"
    speed_limit_mps: float = 10.0

    def lateral(self, y_m: float, back_m: float = 0.0) -> np.ndarray:
        """The point ``y_m`` left of the arm axis, ``back_m`` further towards the node than the end."""
        u = np.array([np.cos(self.heading_out), np.sin(self.heading_out)])
        return self.point - back_m * u + y_m * np.array([-u[1], u[0]])


@dataclass
class CrossSection:
    """Lateral layout of a road (m, reference frame, left positive)."""

    c: float
    lane_lo: float
    lane_hi: float
    edge_r: float
    edge_l: float
    bike_r: float | None
    bike_l: float | None
    park_r: float | None
    park_l: float | None


def cross_section(spec: RoadSpec) -> CrossSection:
    w, nf, nb = spec.lane_width_m, spec.n_fwd, spec.n_bwd
    c = spec.median_m / 2 if nf and nb else -max(nf, nb) * w / 2
    lane_lo = -(c + nf * w) if nf else c
    lane_hi = c + nb * w if nb else -c
    bw, pw = spec.bike_width_m, spec.parking_width_m
    bike_r = lane_lo - bw / 2 if spec.bike and nf else None
    bike_l = lane_hi + bw / 2 if spec.bike and nb else None
    r0 = lane_lo - (bw if bike_r is not None else 0.0)
    l0 = lane_hi + (bw if bike_l is not None else 0.0)
    park_r = r0 - pw / 2 if spec.parking_right else None
    park_l = l0 + pw / 2 if spec.parking_left else None
    edge_r = r0 - (pw if park_r is not None else 0.0)
    edge_l = l0 + (pw if park_l is not None else 0.0)
    return CrossSection(c, lane_lo, lane_hi, edge_r, edge_l, bike_r, bike_l, park_r, park_l)


def breakpoints(rng: np.random.Generator, k_last: int, pocket_k: int, seg_m: tuple[float, float]) -> list[int]:
    """Sorted sample indices (1 m apart) cutting [0, k_last] into lane segments of about ``seg_m`` metres.

    A turn pocket starting at ``pocket_k`` (> 0) is one segment of its own: [pocket_k, k_last].
    """
    end = pocket_k if pocket_k > 0 else k_last
    cuts, k = [0], 0
    while True:
        k += int(rng.uniform(*seg_m))
        if k >= end - 5:
            break
        cuts.append(k)
    cuts.append(end)
    if end != k_last:
        cuts.append(k_last)
    return cuts


def build_road(
    net: RoadNetwork,
    rng: np.random.Generator,
    cfg: MapConfig,
    spec: RoadSpec,
    road: int,
    ref: np.ndarray,
    pocket_b: float,
    pocket_a: float,
) -> tuple[RoadEnd, RoadEnd]:
    """Add the road's lanes and features; pocket_b / pocket_a: left-turn pocket length (m, 0 = none) of the
    forward direction at end b and of the backward direction at end a. ``ref``: (K, 2), 1 m spacing."""
    xs = cross_section(spec)
    normals = left_normals(ref)
    k_last = len(ref) - 1
    ends = (_end(spec, road, False, ref, xs), _end(spec, road, True, ref, xs))
    for direction, n, pocket in ((0, spec.n_fwd, pocket_b), (1, spec.n_bwd, pocket_a)):
        if n == 0:
            continue
        d_ref = ref if direction == 0 else ref[::-1]
        d_norm = normals if direction == 0 else -normals[::-1]
        kp = k_last - int(pocket) if pocket > 0 else -1
        seg_m = cfg.long_segment_length_m if rng.random() < cfg.p_long_segments else cfg.segment_length_m
        cuts = breakpoints(rng, k_last, kp, seg_m)
        bike = (xs.bike_r if direction == 0 else xs.bike_l) is not None
        last, first = _direction_lanes(net, spec, road, direction, d_ref, d_norm, xs, cuts, kp, bike)
        end_in, end_out = (ends[1], ends[0]) if direction == 0 else (ends[0], ends[1])
        end_in.incoming, end_in.has_pocket = last["lanes"], kp > 0
        end_out.outgoing = first["lanes"]
        end_in.bike_in, end_out.bike_out = last["bike"], first["bike"]
    _markings(net, rng, spec, ref, normals, xs, pocket_b, pocket_a)
    _roadside(net, rng, cfg, spec, road, ref, normals, xs)
    return ends


def _direction_lanes(net, spec, road, direction, d_ref, d_norm, xs, cuts, kp, bike):
    w, n = spec.lane_width_m, (spec.n_fwd if direction == 0 else spec.n_bwd)
    r_slots = {k: xs.c + w * (k + 0.5) for k in range(n)}
    if bike:
        r_slots[BIKE] = (-xs.lane_lo if direction == 0 else xs.lane_hi) + spec.bike_width_m / 2
    prev: dict[int, int] = {}
    first: dict = {}
    last: dict = {}
    for k0, k1 in zip(cuts[:-1], cuts[1:]):
        seg: dict[int, int] = {}
        for slot, r in r_slots.items():
            pts = d_ref[k0 : k1 + 1] - r * d_norm[k0 : k1 + 1]
            is_bike = slot == BIKE
            lane = net.add_lane(
                pts,
                spec.bike_width_m if is_bike else w,
                BIKE_SPEED_MPS if is_bike else spec.speed_limit_mps,
                type="bike" if is_bike else "vehicle",
                road=road,
                direction=direction,
                slot=slot,
                k0=k0,
            )
            seg[slot] = lane.index
        if kp > 0 and k0 == kp:
            t = np.clip(np.arange(k1 - k0 + 1) / max(1.0, min(15.0, (k1 - k0) / 2)), 0.0, 1.0)
            r = r_slots[0] * (1.0 - (3 * t**2 - 2 * t**3))
            pts = d_ref[k0 : k1 + 1] - r[:, None] * d_norm[k0 : k1 + 1]
            pocket = net.add_lane(
                pts, max(spec.median_m, 2.8), spec.speed_limit_mps, road=road, direction=direction, slot=POCKET, k0=k0
            )
            seg[POCKET] = pocket.index
        for slot, idx in seg.items():
            net.by_slot[(road, direction, slot, k0)] = idx
            if slot in prev:
                net.link(prev[slot], idx)
        if POCKET in seg and 0 in prev:
            net.link(prev[0], seg[POCKET])
        _neighbours(net, seg, n)
        if not first:
            first = {"lanes": _ordered(seg, n, pocket_first=False), "bike": seg.get(BIKE, -1)}
        last = {"lanes": _ordered(seg, n, pocket_first=True), "bike": seg.get(BIKE, -1)}
        prev = seg
    return last, first


def _ordered(seg: dict[int, int], n: int, pocket_first: bool) -> list[int]:
    lanes = [seg[k] for k in range(n)]
    return ([seg[POCKET]] if pocket_first and POCKET in seg else []) + lanes


def _neighbours(net: RoadNetwork, seg: dict[int, int], n: int) -> None:
    for k in range(n):
        lane = net.lanes[seg[k]]
        if k > 0:
            lane.left.append(seg[k - 1])
        if k < n - 1:
            lane.right.append(seg[k + 1])
    if POCKET in seg:
        net.lanes[seg[POCKET]].right.append(seg[0])
        net.lanes[seg[0]].left.append(seg[POCKET])


def _end(spec: RoadSpec, road: int, at_b: bool, ref: np.ndarray, xs: CrossSection) -> RoadEnd:
    """The road end seen from its node: the outward axis points from the node into the road."""
    h = float(headings(ref[-2:] if at_b else ref[:2])[0])
    end = RoadEnd(
        road,
        at_b,
        ref[-1] if at_b else ref[0],
        float(wrap(h + np.pi)) if at_b else h,
        road_class=spec.road_class,
        speed_limit_mps=spec.speed_limit_mps,
    )
    left, right = (-xs.edge_r, -xs.edge_l) if at_b else (xs.edge_l, xs.edge_r)
    end.left_edge_m, end.right_edge_m = left, right
    end.left_walk_m, end.right_walk_m = left + spec.sidewalk_m / 2, right - spec.sidewalk_m / 2
    return end


def _line(
    net: RoadNetwork,
    kind: str,
    ref: np.ndarray,
    normals: np.ndarray,
    y: float,
    kind_type: str,
    k0: int = 0,
    k1: int | None = None,
) -> None:
    k1 = len(ref) - 1 if k1 is None else k1
    if k1 - k0 >= 1:
        net.add_polyline(kind, ref[k0 : k1 + 1] + y * normals[k0 : k1 + 1], kind_type)


def _markings(net, rng, spec, ref, normals, xs, pocket_b, pocket_a):
    w, k_last = spec.lane_width_m, len(ref) - 1
    for k in range(1, spec.n_fwd):
        _line(net, "line", ref, normals, -(xs.c + w * k), "broken_single_white")
    for k in range(1, spec.n_bwd):
        _line(net, "line", ref, normals, xs.c + w * k, "broken_single_white")
    if spec.n_fwd and spec.n_bwd:
        if spec.median_m > 0:
            m = spec.median_m / 2
            kb = k_last - int(pocket_b) if pocket_b > 0 else k_last
            ka = int(pocket_a)
            _line(net, "line", ref, normals, -m, "solid_single_yellow", 0, kb)
            _line(net, "line", ref, normals, -m, "solid_single_white", kb, k_last)
            _line(net, "line", ref, normals, m, "solid_single_yellow", ka, k_last)
            _line(net, "line", ref, normals, m, "solid_single_white", 0, ka)
        elif spec.road_class != "local" or rng.random() < 0.6:
            kind = "solid_double_yellow" if spec.road_class != "local" else "broken_single_yellow"
            _line(net, "line", ref, normals, 0.0, kind)
    if xs.bike_r is not None:
        _line(net, "line", ref, normals, xs.lane_lo, "solid_single_white")
    if xs.bike_l is not None:
        _line(net, "line", ref, normals, xs.lane_hi, "solid_single_white")
    _line(net, "edge", ref, normals, xs.edge_r, "road_edge_boundary")
    _line(net, "edge", ref, normals, xs.edge_l, "road_edge_boundary")


def _roadside(
    net: RoadNetwork,
    rng: np.random.Generator,
    cfg: MapConfig,
    spec: RoadSpec,
    road: int,
    ref: np.ndarray,
    normals: np.ndarray,
    xs: CrossSection,
) -> None:
    sw, k_last = spec.sidewalk_m, len(ref) - 1
    h = headings(ref)
    sides = []
    for side in (-1.0, 1.0):
        edge = xs.edge_r if side < 0 else xs.edge_l
        walk = edge + side * sw / 2
        net.add_walkway(ref + walk * normals)
        sides.append(len(net.walkways) - 1)
        if cfg.emit_sidewalk_outer:
            _line(net, "edge", ref, normals, edge + side * sw, "sidewalk_outer")
        taken = _driveways(net, rng, cfg, ref, normals, h, edge, side, sw)
        park = xs.park_r if side < 0 else xs.park_l
        if park is not None:
            forward = (side < 0 and spec.n_fwd > 0) or spec.n_bwd == 0
            _parking_lane(net, rng, ref, normals, h, park, 0.0 if forward else np.pi, taken, k_last)
    net.sidewalk_pairs.append((sides[0], sides[1], road))
    if cfg.emit_drivable_areas:
        poly = np.concatenate([ref + xs.edge_r * normals, (ref + xs.edge_l * normals)[::-1]])
        net.add_polygon("drivable", poly[:: max(1, len(ref) // 40)] if len(ref) > 80 else poly)


def _driveways(net, rng, cfg, ref, normals, h, edge, side, sw) -> list[tuple[int, int]]:
    """Driveway polygons across the sidewalk (sometimes into a parking lot); returns their index ranges."""
    k_last = len(ref) - 1
    count = rng.poisson(k_last / 100.0 * rng.uniform(*cfg.driveways_per_100m) / 2)
    taken: list[tuple[int, int]] = []
    has_lot = False
    for _ in range(int(count)):
        k = int(rng.integers(12, max(13, k_last - 12)))
        half = int(rng.uniform(2.0, 3.5))
        if any(a - 4 <= k <= b + 4 for a, b in taken) or k - half < 1 or k + half >= k_last:
            continue
        taken.append((k - half, k + half))
        depth = sw + float(rng.uniform(4.5, 9.0))
        lot = not has_lot and 25 < k < k_last - 25 and rng.random() < cfg.p_parking_lot / 2
        has_lot = has_lot or lot
        quad = _band(ref, normals, k - half, k + half, edge, edge + side * depth)
        net.add_polygon("driveway", quad)
        if lot:
            _parking_lot(net, rng, ref, normals, h, k, edge + side * depth, side)
        elif rng.random() < 0.4:
            p = ref[k] + (edge + side * (sw + (depth - sw) / 2)) * normals[k]
            net.parking.append(ParkingSpot(p, float(h[k] + side * np.pi / 2 + rng.choice([0, np.pi])), True))
    return taken


def _band(ref, normals, k0, k1, y0, y1) -> np.ndarray:
    """A quadrilateral between lateral offsets y0 and y1 over reference samples k0..k1."""
    a, b = ref[k0], ref[k1]
    return np.array([a + y0 * normals[k0], b + y0 * normals[k1], b + y1 * normals[k1], a + y1 * normals[k0]])


def _parking_lot(net, rng, ref, normals, h, k, y_front, side) -> None:
    k_last = len(ref) - 1
    half = int(rng.uniform(12.0, 25.0))
    k0, k1 = max(15, k - half), min(k_last - 15, k + half)
    depth = float(rng.uniform(18.0, 30.0))
    net.add_polygon("driveway", _band(ref, normals, k0, k1, y_front, y_front + side * depth))
    rows = max(1, int(depth // 9))
    for row in range(rows):
        y = y_front + side * (2.8 + row * 9.0 + (4.5 if row % 2 else 0.0))
        if abs(y - y_front) > depth - 2.5:
            break
        for kk in range(k0 + 2, k1 - 1, 3):
            if rng.random() < 0.55:
                p = ref[kk] + y * normals[kk]
                net.parking.append(ParkingSpot(p, float(h[kk] + side * np.pi / 2 + (np.pi if row % 2 else 0.0)), True))


def _parking_lane(net, rng, ref, normals, h, y, heading_off, taken, k_last) -> None:
    k = int(rng.uniform(4.0, 12.0))
    while k < k_last - 6:
        if not any(a - 4 <= k <= b + 4 for a, b in taken):
            net.parking.append(ParkingSpot(ref[k] + y * normals[k], float(h[k] + heading_off), False, 5.6))
        k += int(rng.uniform(6.5, 9.0))
