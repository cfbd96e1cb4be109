"""Rigid motion of maps and tracks, so synthetic worlds sit in arbitrary map frames like real ones."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from densetnt.synth.roads.geometry import rotation
from densetnt_rt.scene import MapData, Track


@dataclass(frozen=True)
class RigidMotion:
    """p -> R(angle) p + shift, headings + angle."""

    angle_rad: float
    shift: np.ndarray

    @property
    def matrix(self) -> np.ndarray:
        return rotation(self.angle_rad)

    def points(self, p: np.ndarray) -> np.ndarray:
        return np.asarray(p) @ self.matrix.T + self.shift

    def map(self, m: MapData) -> MapData:
        pts = self.points
        return MapData(
            lanes=tuple(replace(ln, centerline=pts(ln.centerline)) for ln in m.lanes),
            road_lines=tuple(replace(x, points=pts(x.points)) for x in m.road_lines),
            road_edges=tuple(replace(x, points=pts(x.points)) for x in m.road_edges),
            crosswalks=tuple(replace(x, points=pts(x.points)) for x in m.crosswalks),
            drivable_areas=tuple(replace(x, points=pts(x.points)) for x in m.drivable_areas),
            driveways=tuple(replace(x, points=pts(x.points)) for x in m.driveways),
            stop_signs=tuple(replace(x, position=pts(x.position)) for x in m.stop_signs),
        )

    def track(self, t: Track) -> Track:
        st = t.states.copy()
        valid = st[:, 5] > 0.5
        st[valid, 0:2] = self.points(st[valid, 0:2])
        st[valid, 3:5] = st[valid, 3:5] @ self.matrix.T
        st[valid, 2] = np.angle(np.exp(1j * (st[valid, 2] + self.angle_rad)))
        return replace(t, states=st)
