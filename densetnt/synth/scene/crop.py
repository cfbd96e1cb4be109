"""Cut a map down to the features near a point, like a recorded scene's map around the self-driving car."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from densetnt_rt.scene import MapData, SignalState

KINDS = ("lanes", "road_lines", "road_edges", "crosswalks", "drivable_areas", "driveways", "stop_signs")


def _points(kind: str, feature) -> np.ndarray:
    if kind == "lanes":
        return feature.centerline
    if kind == "stop_signs":
        return feature.position.reshape(1, 2)
    return feature.points


class MapCropper:
    """Precomputes every feature's points once, so cropping one map many times is cheap."""

    def __init__(self, m: MapData) -> None:
        self.map = m
        self.index: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for kind in KINDS:
            feats = getattr(m, kind)
            if feats:
                pts = [_points(kind, f) for f in feats]
                starts = np.cumsum([0] + [len(p) for p in pts[:-1]])
                self.index[kind] = (np.concatenate(pts), starts)

    def near(self, kind: str, centers: np.ndarray, radius_m: float) -> np.ndarray:
        """(F,) bool: features of ``kind`` with a point within ``radius_m`` of one of ``centers`` (C, 2)."""
        if kind not in self.index:
            return np.zeros(0, dtype=bool)
        pts, starts = self.index[kind]
        c = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
        d2 = ((pts[:, None, :] - c[None]) ** 2).sum(-1).min(axis=1)
        return np.minimum.reduceat(d2, starts) < radius_m * radius_m

    def __call__(self, centers: np.ndarray, radius_m: float) -> MapData:
        """The features near ``centers`` ((2,) or (C, 2), e.g. the SDC's path); lane links and stop-sign lanes
        to dropped lanes are removed."""
        keep = {kind: self.near(kind, centers, radius_m) for kind in KINDS}
        picked = {kind: [f for f, k in zip(getattr(self.map, kind), keep[kind]) if k] for kind in KINDS}
        ids = {ln.id for ln in picked["lanes"]}
        lanes = [_relink(ln, ids) for ln in picked["lanes"]]
        stops = [replace(s, lanes=tuple(i for i in s.lanes if i in ids)) for s in picked["stop_signs"]]
        return MapData(
            lanes=tuple(lanes),
            road_lines=tuple(picked["road_lines"]),
            road_edges=tuple(picked["road_edges"]),
            crosswalks=tuple(picked["crosswalks"]),
            drivable_areas=tuple(picked["drivable_areas"]),
            driveways=tuple(picked["driveways"]),
            stop_signs=tuple(s for s in stops if s.lanes),
        )


def _relink(lane, ids: set[str]):
    links = (lane.predecessors, lane.successors, lane.left_neighbors, lane.right_neighbors)
    if all(i in ids for group in links for i in group):
        return lane
    kept = [tuple(i for i in group if i in ids) for group in links]
    return replace(lane, predecessors=kept[0], successors=kept[1], left_neighbors=kept[2], right_neighbors=kept[3])


def crop_signals(signals: tuple[SignalState, ...], m: MapData) -> tuple[SignalState, ...]:
    ids = {ln.id for ln in m.lanes}
    return tuple(s for s in signals if s.lane in ids)
