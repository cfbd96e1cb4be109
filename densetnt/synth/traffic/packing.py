"""Many routes packed into padded arrays for the vectorised traffic simulation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt.synth.traffic.route import ROUTE_DS_M, Route


@dataclass
class PackedRoutes:
    """N routes over M samples and L + 1 lanes (the last one a dummy for padding).

    lane, lane_s, lane2, lane2_s: (N, M) per sample (see :class:`Route`); m: (N,) samples per route;
    cap: (N, M) speed limit per sample from the lane limit, the driver's factor, curves and braking ahead;
    off, lo, hi: (N, L + 1) lane tables of the routes' own lanes (NaN: not on the route);
    view_off, view_lo, view_hi: (L + 1, N) the same plus nearby lanes, lane-major, for finding leaders;
    gate_s, gate_lane: (N, G) junction entries (inf / dummy padding).
    """

    lane: np.ndarray
    lane_s: np.ndarray
    lane2: np.ndarray
    lane2_s: np.ndarray
    m: np.ndarray
    cap: np.ndarray
    off: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    view_off: np.ndarray
    view_lo: np.ndarray
    view_hi: np.ndarray
    gate_s: np.ndarray
    gate_lane: np.ndarray

    @property
    def length_m(self) -> np.ndarray:
        return (self.m - 1) * ROUTE_DS_M


def pack_routes(
    routes: list[Route], lanes: int, v_factor: np.ndarray, lat_accel: np.ndarray, decel: np.ndarray
) -> PackedRoutes:
    """Pad ``routes`` to arrays; ``lanes`` counts the dummy lane. v_factor, lat_accel, decel: (N,) drivers."""
    n, m = len(routes), max(len(r.lane) for r in routes)
    dummy = lanes - 1
    lane, lane2 = np.full((n, m), dummy), np.full((n, m), dummy)
    lane_s, lane2_s, cap0 = np.zeros((n, m)), np.zeros((n, m)), np.full((n, m), np.inf)
    own, near = np.full((3, n, lanes), np.nan), np.full((3, n, lanes), np.nan)
    g = max(len(r.gates) for r in routes) + 1
    gate_s, gate_lane = np.full((n, g), np.inf), np.full((n, g), dummy)
    for i, r in enumerate(routes):
        k = len(r.lane)
        lane[i, :k], lane_s[i, :k] = np.where(r.lane >= 0, r.lane, dummy), r.lane_s  # off the lanes: the dummy
        lane2[i, :k], lane2_s[i, :k] = np.where(r.lane2 >= 0, r.lane2, dummy), r.lane2_s
        cap0[i, :k] = np.minimum(
            v_factor[i] * r.limit_mps, np.sqrt(lat_accel[i] / np.maximum(np.abs(r.curvature), 1e-4))
        )
        for table, out in ((r.table, own), (r.nearby, near)):
            for ln, values in table.items():
                out[:, i, ln] = values
        for j, (gs, gl) in enumerate(r.gates):
            gate_s[i, j], gate_lane[i, j] = gs, gl
    view = np.where(np.isnan(own), near, own)
    view_t = [np.ascontiguousarray(v.T) for v in view]
    return PackedRoutes(
        lane,
        lane_s,
        lane2,
        lane2_s,
        np.array([len(r.lane) for r in routes]),
        braking_envelope(cap0, decel * 0.8),
        own[0],
        own[1],
        own[2],
        *view_t,
        gate_s,
        gate_lane,
    )


def braking_envelope(cap: np.ndarray, decel: np.ndarray) -> np.ndarray:
    """(N, M) the highest speed at each sample from which every later speed cap is reachable at ``decel``."""
    s = np.arange(cap.shape[1]) * ROUTE_DS_M
    a = cap**2 + 2.0 * decel[:, None] * s[None, :]
    env = np.minimum.accumulate(a[:, ::-1], axis=1)[:, ::-1] - 2.0 * decel[:, None] * s[None, :]
    return np.sqrt(np.maximum(env, 0.0))
