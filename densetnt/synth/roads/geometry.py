"""Plane-geometry helpers on polylines: (P, 2) float64 arrays of points in driving order."""

from __future__ import annotations

import numpy as np

from densetnt_rt.vectorise.polylines import resample_polylines


def arc_length(points: np.ndarray) -> np.ndarray:
    """(P,) cumulative arc length, starting at 0."""
    seg = np.hypot(*np.diff(points, axis=0).T)
    return np.concatenate([[0.0], np.cumsum(seg)])


def resample(points: np.ndarray, spacing_m: float) -> np.ndarray:
    """Evenly spaced points about ``spacing_m`` apart, end points kept: (M, 2), M >= 2 (the runtime's
    resampling, so generated maps and the vectoriser agree on what "1 m apart" means)."""
    return resample_polylines([points], spacing_m)[0]


def tangents(points: np.ndarray) -> np.ndarray:
    """(P, 2) unit tangents (central differences, one-sided at the ends)."""
    d = np.gradient(points, axis=0)
    n = np.hypot(d[:, 0], d[:, 1])[:, None]
    return d / np.maximum(n, 1e-9)


def left_normals(points: np.ndarray) -> np.ndarray:
    """(P, 2) unit normals pointing left of the driving direction."""
    t = tangents(points)
    return np.column_stack([-t[:, 1], t[:, 0]])


def headings(points: np.ndarray) -> np.ndarray:
    """(P,) heading of the tangent, radians."""
    t = tangents(points)
    return np.arctan2(t[:, 1], t[:, 0])


def unit(angle_rad: float) -> np.ndarray:
    return np.array([np.cos(angle_rad), np.sin(angle_rad)])


def hermite(p0: np.ndarray, h0: float, p1: np.ndarray, h1: float, n: int, scale: float | None = None) -> np.ndarray:
    """(n, 2) cubic Hermite curve from p0 heading h0 to p1 heading h1.

    The tangent length makes a circular arc when the geometry allows it (exact for symmetric turns).
    """
    chord = float(np.hypot(*(p1 - p0)))
    if scale is None:
        turn = abs(wrap(h1 - h0))
        scale = 1.0 if turn < 1e-3 else 2.0 * np.tan(turn / 4.0) / max(np.sin(turn / 2.0), 0.2)
    m = scale * chord
    t = np.linspace(0.0, 1.0, n)[:, None]
    h00, h10, h01, h11 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2
    return h00 * p0 + h10 * m * unit(h0) + h01 * p1 + h11 * m * unit(h1)


def arc(center: np.ndarray, radius_m: float, a0: float, a1: float, spacing_m: float) -> np.ndarray:
    """Points on a circle from angle a0 to a1 (counter-clockwise when a1 > a0)."""
    n = max(2, int(abs(a1 - a0) * radius_m / spacing_m) + 1)
    a = np.linspace(a0, a1, n)
    return center + radius_m * np.column_stack([np.cos(a), np.sin(a)])


def wrap(angle_rad: float | np.ndarray) -> float | np.ndarray:
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(angle_rad) + np.pi) % (2 * np.pi) - np.pi


def rotation(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s], [s, c]])


def distance_to_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """(N,) distance from each point (N, 2) to the polyline (P, 2)."""
    a, d = line[:-1], np.diff(line, axis=0)  # (S, 2)
    dd = np.maximum((d**2).sum(1), 1e-12)
    rel = points[:, None, :] - a[None]  # (N, S, 2)
    t = np.clip((rel * d[None]).sum(-1) / dd, 0.0, 1.0)
    closest = a[None] + t[..., None] * d[None]
    return np.sqrt(((points[:, None, :] - closest) ** 2).sum(-1)).min(axis=1)


class PolylineIndex:
    """Many polylines concatenated once, for fast "which are near this point" queries."""

    def __init__(self, polylines: list[np.ndarray]) -> None:
        self.count = len(polylines)
        if polylines:
            self.points = np.concatenate(polylines)
            self.starts = np.cumsum([0] + [len(p) for p in polylines[:-1]])

    def min_dist2(self, center: np.ndarray) -> np.ndarray:
        """(F,) squared distance from ``center`` to the nearest point of each polyline."""
        if self.count == 0:
            return np.zeros(0)
        d2 = (self.points[:, 0] - center[0]) ** 2 + (self.points[:, 1] - center[1]) ** 2
        return np.minimum.reduceat(d2, self.starts)

    def near(self, center: np.ndarray, radius_m: float) -> np.ndarray:
        """(F,) bool: a point of the polyline lies within ``radius_m`` of ``center``."""
        return self.min_dist2(center) < radius_m * radius_m
