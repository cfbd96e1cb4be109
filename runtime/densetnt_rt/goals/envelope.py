"""The kinematic envelope: goal cells a target can reach from its current pose whatever the map says.

In the target frame (heading +y) every point p = (x, y) lies on exactly one circular arc that leaves the origin
along +y: curvature kappa = 2 x / |p|^2, arc length s = |phi| |p|^2 / |x| with phi = atan2(x, y) (s = y for
x = 0). A cell is in the envelope when that arc is drivable (|kappa| <= the target's largest curvature) and
short enough (s <= v T + a T^2 / 2), or when it lies within the margin of the sharpest drivable arc.
"""

from __future__ import annotations

import numpy as np

from densetnt_rt.goals.config import GoalConfig


def max_curvature_per_m(speed_mps: float, config: GoalConfig) -> float:
    """Largest curvature (1/m) at ``speed_mps``: lateral acceleration bound, capped by the turning radius."""
    by_accel = config.envelope_lat_accel_mps2 / max(speed_mps, 1e-3) ** 2
    return min(by_accel, 1.0 / config.envelope_min_turn_radius_m)


def max_travel_m(speed_mps: float, config: GoalConfig) -> float:
    """Longest arc length (m) within the horizon: v T + a T^2 / 2."""
    t = config.envelope_horizon_s
    return speed_mps * t + 0.5 * config.envelope_accel_mps2 * t * t


def arc_length_and_curvature(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 2) local points -> (N,) arc length (m) and (N,) signed curvature (1/m) of the arc from the origin
    tangent to +y; points behind on the axis get an infinite length."""
    x, y = points[:, 0], points[:, 1]
    d2 = x * x + y * y
    ax = np.abs(x)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ax > 1e-9, np.abs(np.arctan2(x, y)) * d2 / ax, np.where(y >= 0, y, np.inf))
        kappa = np.where(d2 > 0, 2.0 * x / d2, 0.0)
    return s, kappa


def envelope_cells(
    speed_mps: float, config: GoalConfig, box_m: tuple[float, float, float, float] | None = None
) -> np.ndarray:
    """(N, 2) int64 cells (multiples of ``config.spacing_m``) of the envelope, on the coarser
    ``envelope_spacing_m`` lattice, sorted by (x, y). ``box_m`` (x_min, x_max, y_min, y_max): only the envelope's
    cells within it (the caller's submap: the others would be clipped), each the same as without it."""
    s_max = max_travel_m(speed_mps, config)
    k_max = max_curvature_per_m(speed_mps, config)
    margin_max = config.envelope_margin_m + config.envelope_margin_per_m * s_max
    lateral = min(s_max, 0.5 * k_max * s_max * s_max) + margin_max
    behind = min(s_max, 2.0 / k_max) + margin_max
    step = int(round(config.envelope_spacing_m / config.spacing_m))
    cell = config.spacing_m * step
    kx = [-np.floor(lateral / cell), np.floor(lateral / cell)]  # the grid's first and last column, in cells
    ky = [-np.floor(behind / cell), np.floor((s_max + margin_max) / cell)]
    if box_m is not None:
        kx = [max(kx[0], np.ceil(box_m[0] / cell)), min(kx[1], np.floor(box_m[1] / cell))]
        ky = [max(ky[0], np.ceil(box_m[2] / cell)), min(ky[1], np.floor(box_m[3] / cell))]
    xs = np.arange(kx[0], kx[1] + 1) * cell
    ys = np.arange(ky[0], ky[1] + 1) * cell
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pts = np.stack([gx.ravel(), gy.ravel()], 1)
    s, kappa = arc_length_and_curvature(pts)
    margin = config.envelope_margin_m + config.envelope_margin_per_m * np.minimum(s, s_max)
    inside = (np.abs(kappa) <= k_max) & (s <= s_max + margin)
    # cells turning tighter than allowed: keep those within the margin of the sharpest arc (centre (+-R, 0))
    r = 1.0 / k_max
    off_arc = np.abs(np.hypot(np.abs(pts[:, 0]) - r, pts[:, 1]) - r)
    along = r * np.arctan2(pts[:, 1], r - np.abs(pts[:, 0])) % (2 * np.pi * r)  # arc length to the projection
    near_sharpest = (off_arc <= config.envelope_margin_m + config.envelope_margin_per_m * along) & (along <= s_max)
    keep = inside | (near_sharpest & (np.abs(kappa) > k_max))
    return np.round(pts[keep] / config.spacing_m).astype(np.int64)
