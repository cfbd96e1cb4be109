"""Scene-level work shared by every target of a scene: map resampling, segmenting, attributes, histories."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from densetnt_rt.scene.model import AGENT_TYPES, LANE_TYPES, VX, VY, Scene
from densetnt_rt.vectorise import features as F
from densetnt_rt.vectorise.config import VectoriserConfig
from densetnt_rt.vectorise.history import repair_histories
from densetnt_rt.vectorise.lane_route import lane_graph
from densetnt_rt.vectorise.polylines import cut_segments, resample_polylines

DEFAULT_LANE_WIDTH_M = {"vehicle": 3.7, "bus": 3.7, "bike": 1.8}
REGION_MARGIN_M = 20.0


@dataclass(frozen=True)
class PreparedScene:
    """World-frame arrays computed once per scene.

    seg_points: (S, Q, 2) float64 map segment points (Q = points_per_segment), seg_mask: (S, Q) bool,
    seg_attr: (S, F) float32 static features of each segment (kind, lane type, signal, ...),
    lane_points: (M, 2) float64 the resampled lane centreline points near the targets, lane_owner: (M,) int64
    lane index, lane_k: (M,) int64 index of the point along its lane, lane_width_m: (num_lanes,) float64, hist: (A, H, 6) float64 last H observed states of every agent,
    agent_attr: (A, F) float32 static agent features, agent_ids: track ids of the A agents; seg_ids: (S,) int64
    each segment's index in the map's :class:`MapGeometry` when prepared from one (the same segment in every frame
    of that map), else None. seg_lane: (S,) int64 the lane a segment lies on (-1: not a lane), seg_arc_m: (S, Q)
    float64 each point's arc length along that lane (0 for other segments), lane_length_m: (num_lanes,) float64;
    lane_graph: the map's :func:`~densetnt_rt.vectorise.lane_route.lane_graph` (``config.lane_route`` only).
    """

    scene: Scene
    config: VectoriserConfig
    seg_points: np.ndarray
    seg_mask: np.ndarray
    seg_attr: np.ndarray
    lane_points: np.ndarray
    lane_owner: np.ndarray
    lane_k: np.ndarray
    lane_width_m: np.ndarray
    hist: np.ndarray
    agent_attr: np.ndarray
    agent_ids: tuple[str, ...]
    target_ids: tuple[str, ...]
    seg_ids: np.ndarray | None = None
    seg_lane: np.ndarray | None = None
    seg_arc_m: np.ndarray | None = None
    lane_length_m: np.ndarray | None = None
    lane_graph: tuple | None = None


def region_boxes(now: np.ndarray, config: VectoriserConfig) -> np.ndarray:
    """(R, 4) float64 world boxes (xmin, ymin, xmax, ymax) around each target's submap (circle or capsule),
    grown by ``REGION_MARGIN_M`` so that goal sampling near its edge sees every lane point it needs: now (R, 6)
    float64 the targets' current states."""
    boxes = []
    r = config.radius_m + REGION_MARGIN_M
    for x, y, heading, vx, vy in now[:, [0, 1, 2, VX, VY]]:
        ahead = np.array([config.center_ahead_m, config.center_ahead_m + config.submap_extra_m(np.hypot(vx, vy))])
        cx, cy = x + ahead * np.cos(heading), y + ahead * np.sin(heading)
        boxes.append([cx.min() - r, cy.min() - r, cx.max() + r, cy.max() + r])
    return np.array(boxes, dtype=np.float64).reshape(-1, 4)


def _current_states(
    scene: Scene, hist: np.ndarray, agent_ids: tuple[str, ...], target_ids: Sequence[str]
) -> np.ndarray:
    """(R, 6) float64 each target's current state as the model reads it (from ``hist``, repaired); a target
    without an observed step in the window keeps its recorded one (it is refused later, by name)."""
    row = {tid: i for i, tid in enumerate(agent_ids)}
    c = scene.current_index
    return np.array(
        [hist[row[t], -1] if t in row else np.nan_to_num(scene.track(t).states[c]) for t in target_ids],
        dtype=np.float64,
    ).reshape(-1, 6)


@dataclass(frozen=True)
class MapGeometry:
    """Every map polyline of one scene map resampled and cut into segments, no region cut: computed once and reused
    for every frame of that map (:class:`~densetnt_rt.predictor.StreamingPredictor`).

    points (M, 2) float64, owner (M,) int64, k (M,) int64 as from ``resample_polylines``; n_lane_points: the
    lanes' points come first; seg_idx (S, Q) int64 into the points, seg_mask (S, Q) bool, seg_owner (S,) int64;
    seg_box (S, 4) float64 each segment's (xmin, ymin, xmax, ymax); lane_width_m (num_lanes,) float64;
    lane_length_m (num_lanes,) float64 and lane_graph (:func:`~densetnt_rt.vectorise.lane_route.lane_graph`) with
    ``config.lane_route``, else None: the map's lane graph, built once (inferring links costs O(lanes^2)).
    """

    points: np.ndarray
    owner: np.ndarray
    k: np.ndarray
    n_lane_points: int
    seg_idx: np.ndarray
    seg_mask: np.ndarray
    seg_owner: np.ndarray
    seg_box: np.ndarray
    lane_width_m: np.ndarray
    lane_length_m: np.ndarray | None = None
    lane_graph: tuple | None = None


def _map_polylines(scene: Scene, config: VectoriserConfig) -> list[np.ndarray]:
    """Every map polyline, lanes first, closed ones closed (the order of :func:`_map_attrs`)."""
    polylines = [l.centerline for l in scene.map.lanes]
    for _, items, closed in _other_polylines(scene, config):
        polylines += [_close(p) if closed else p for p in items]
    return polylines


def _map_attrs(scene: Scene, config: VectoriserConfig) -> np.ndarray:
    """(num map polylines, F) float32 static features, lanes first (signals: the scene's current step)."""
    attrs = [_lane_attrs(scene)]
    for kind, items, _ in _other_polylines(scene, config):
        a = np.zeros((len(items), F.NUM_FEATURES), dtype=np.float32)
        a[:, F.KIND + F.KINDS.index(kind)] = 1.0
        attrs.append(a)
    return np.concatenate(attrs)


def _lane_widths(scene: Scene) -> np.ndarray:
    lanes = scene.map.lanes
    return np.array(
        [l.width_m if l.width_m is not None else DEFAULT_LANE_WIDTH_M[l.type] for l in lanes], dtype=np.float64
    )


def _lane_lengths(scene: Scene) -> np.ndarray:
    """(num_lanes,) float64 centreline lengths."""
    return np.array([np.hypot(*np.diff(l.centerline, axis=0).T).sum() for l in scene.map.lanes], dtype=np.float64)


def _segment_arcs(length: np.ndarray, config: VectoriserConfig, k: np.ndarray, idx: np.ndarray, seg_owner: np.ndarray):
    """seg_lane (S,) int64 (-1: not a lane) and seg_arc_m (S, Q) float64 from the lane lengths (num_lanes,)
    float64: the arc length of resampled point k of a lane of length L is k * L / (n - 1), n its point count
    (:func:`~densetnt_rt.vectorise.polylines.resample_polylines`)."""
    n_lanes = len(length)
    seg_lane = np.where(seg_owner < n_lanes, seg_owner, -1)
    step = np.append(length / np.maximum(1, np.round(length / config.point_spacing_m)), 0.0)  # [-1]: no lane
    return seg_lane, k[idx] * step[seg_lane][:, None]


def map_geometry(scene: Scene, config: VectoriserConfig) -> MapGeometry:
    """The whole map of ``scene`` resampled and segmented (the part of :func:`prepare_scene` that depends on the
    map alone)."""
    pts, owner, k = resample_polylines(
        _map_polylines(scene, config), config.point_spacing_m, None, config.points_per_segment - 1
    )
    idx, mask, seg_owner = cut_segments(owner, k, config.points_per_segment)
    seg = pts[idx]  # (S, Q, 2); padding repeats a real point, so it never widens a box
    box = np.concatenate([seg.min(1), seg.max(1)], 1) if len(seg) else np.zeros((0, 4))
    n_lane = int(np.searchsorted(owner, len(scene.map.lanes)))
    length, graph = (_lane_lengths(scene), lane_graph(scene)) if config.lane_route else (None, None)
    return MapGeometry(pts, owner, k, n_lane, idx, mask, seg_owner, box, _lane_widths(scene), length, graph)


def prepare_scene(
    scene: Scene,
    config: VectoriserConfig,
    target_ids: Sequence[str] | None = None,
    geometry: MapGeometry | None = None,
) -> PreparedScene:
    """Do every target-independent step of vectorisation for ``target_ids`` (default: the scene's targets),
    resampling only the map near them, or taking the map near them from ``geometry`` (the same map's
    :func:`map_geometry`: the same polylines, segments and goal candidates come out). Reads only observed
    states."""
    target_ids = tuple(scene.targets if target_ids is None else target_ids)
    hist, agent_attr, agent_ids = _agents(scene, config)
    boxes = region_boxes(_current_states(scene, hist, agent_ids, target_ids), config)
    all_attr = _map_attrs(scene, config)  # per frame: signals change, the geometry does not
    if geometry is None:
        # one pass over every map polyline (lanes first): a call per kind cost ~0.3 ms of numpy overhead each
        chunk = config.points_per_segment - 1
        polylines = _map_polylines(scene, config)
        all_pts, all_owner, all_k = resample_polylines(polylines, config.point_spacing_m, boxes, chunk)
        n_lane = int(np.searchsorted(all_owner, len(scene.map.lanes)))  # sorted by (owner, k): lanes first
        idx, mask, seg_owner = cut_segments(all_owner, all_k, config.points_per_segment)
        widths = _lane_widths(scene)
        seg_ids = None
    else:
        all_pts, all_owner, all_k, n_lane, idx, mask, seg_owner, widths, seg_ids = _near_regions(geometry, boxes)
    seg_lane = seg_arc = lane_length = graph = None
    if config.lane_route:
        if geometry is not None and geometry.lane_length_m is not None:
            lane_length, graph = geometry.lane_length_m, geometry.lane_graph
        else:
            lane_length, graph = _lane_lengths(scene), lane_graph(scene)
        seg_lane, seg_arc = _segment_arcs(lane_length, config, all_k, idx, seg_owner)
    return PreparedScene(
        scene=scene,
        config=config,
        seg_points=all_pts[idx],
        seg_mask=mask,
        seg_attr=all_attr[seg_owner],
        lane_points=all_pts[:n_lane],
        lane_owner=all_owner[:n_lane],
        lane_k=all_k[:n_lane],
        lane_width_m=widths,
        hist=hist,
        agent_attr=agent_attr,
        agent_ids=agent_ids,
        target_ids=target_ids,
        seg_ids=seg_ids,
        seg_lane=seg_lane,
        seg_arc_m=seg_arc,
        lane_length_m=lane_length,
        lane_graph=graph,
    )


def _near_regions(g: MapGeometry, boxes: np.ndarray):
    """The segments of ``g`` whose box meets a region box, and their points (renumbered, still sorted by
    (owner, k), lanes first): the arrays :func:`prepare_scene` builds from a region-cut resampling."""
    b = boxes[None]  # (1, R, 4)
    s = g.seg_box[:, None]  # (S, 1, 4)
    hit = (
        (s[..., 0] <= b[..., 2]) & (s[..., 2] >= b[..., 0]) & (s[..., 1] <= b[..., 3]) & (s[..., 3] >= b[..., 1])
    ).any(1)
    used = np.zeros(len(g.points), dtype=bool)
    used[g.seg_idx[hit][g.seg_mask[hit]]] = True
    keep = np.flatnonzero(used)
    new_index = np.cumsum(used) - 1
    n_lane = int(np.searchsorted(keep, g.n_lane_points))
    return (
        g.points[keep],
        g.owner[keep],
        g.k[keep],
        n_lane,
        new_index[g.seg_idx[hit]],
        g.seg_mask[hit],
        g.seg_owner[hit],
        g.lane_width_m,
        np.flatnonzero(hit),
    )


def _close(points: np.ndarray) -> np.ndarray:
    return np.concatenate([points, points[:1]])


def _other_polylines(scene: Scene, config: VectoriserConfig):
    m = scene.map
    if config.include_road_edges:
        yield "road_edge", [p.points for p in m.road_edges], False
    if config.include_road_lines:
        yield "road_line", [p.points for p in m.road_lines], False
    if config.include_crosswalks:
        yield "crosswalk", [p.points for p in m.crosswalks], True


def _lane_attrs(scene: Scene) -> np.ndarray:
    """(num_lanes, F) float32 static lane features."""
    lanes = scene.map.lanes
    a = np.zeros((len(lanes), F.NUM_FEATURES), dtype=np.float32)
    a[:, F.KIND + F.KINDS.index("lane")] = 1.0
    signal = {s.lane: F.SIGNAL_CLASS.get(s.state) for s in scene.signals}
    stop = {lane_id for s in scene.map.stop_signs for lane_id in s.lanes}
    _check_vocab([lane.type for lane in lanes], LANE_TYPES, lambda i: f"map.lanes[{i}] (id {lanes[i].id}).type")
    for i, lane in enumerate(lanes):
        a[i, F.LANE_TYPE + LANE_TYPES.index(lane.type)] = 1.0
        a[i, F.IS_INTERSECTION] = float(lane.is_intersection)
        cls = signal.get(lane.id)
        if cls is not None:
            a[i, F.SIGNAL + cls] = 1.0
        a[i, F.STOP_SIGN] = float(lane.id in stop)
    return a


def _check_vocab(types: list[str], vocab: tuple[str, ...], where: Callable[[int], str]) -> None:
    """A clear error naming the field (``where(i)`` of the first bad one) for a type outside ``vocab``."""
    if not set(types) <= set(vocab):
        i = next(i for i, t in enumerate(types) if t not in vocab)
        raise ValueError(f"{where(i)}: {types[i]!r} is not one of {', '.join(vocab)}")


def _agents(scene: Scene, config: VectoriserConfig) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Histories (A, H, 6) of the agents with at least one valid observed state (non-finite numbers repaired:
    :func:`repair_histories`), and their static features."""
    h, c = config.history_steps, scene.current_index
    lo = max(0, c - h + 1)
    kept = [t for t in scene.tracks if t.valid[lo : c + 1].any()]
    hist = np.zeros((len(kept), h, 6))
    for i, t in enumerate(kept):
        window = t.states[lo : c + 1]
        hist[i, h - len(window) :] = window
    hist = repair_histories(hist, scene.dt_s)
    attr = np.zeros((len(kept), F.NUM_FEATURES), dtype=np.float32)
    attr[:, F.KIND + F.KINDS.index("agent")] = 1.0
    _check_vocab([t.type for t in kept], AGENT_TYPES, lambda i: f"track {kept[i].id!r}.type")
    for i, t in enumerate(kept):
        attr[i, F.AGENT_TYPE + AGENT_TYPES.index(t.type)] = 1.0
        attr[i, F.IS_SDC] = float(t.id == scene.sdc)
        attr[i, F.SIZE] = (t.length_m, t.width_m)
    return hist, attr, tuple(t.id for t in kept)
