"""Pedestrians (and cyclists riding on the sidewalk): walks over the sidewalk/crosswalk graph.

They keep to sidewalks, cross at crosswalks (waiting for the walk phase at signals), now and then
pause, turn back, jaywalk, walk in small groups or stand still.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt.synth.config import PedestrianConfig
from densetnt.synth.roads.geometry import arc_length, tangents
from densetnt.synth.roads.network import RoadNetwork
from densetnt.synth.traffic.signals import STOP, SignalPlan

DS_M = 0.25
TURN_ACCEL_MPS2 = 0.8
SMOOTH = 6  # samples each side of the corner-rounding filter (1.5 m)


@dataclass
class WalkPlan:
    """One walker. xy: (M, 2) path every DS_M; waits: (W, 3) rows (path s, node, group) of crossings."""

    xy: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray
    waits: np.ndarray
    speed_mps: float
    pause: tuple[float, float]
    lateral_m: float
    kind: str
    standing: bool
    jaywalk: tuple[np.ndarray, np.ndarray, int] | None = None  # crossing segment a, b and the road crossed


def walk_graph(net: RoadNetwork) -> dict[int, list[tuple[int, bool]]]:
    adj: dict[int, list[tuple[int, bool]]] = {}
    for i, w in enumerate(net.walkways):
        adj.setdefault(w.a, []).append((i, True))
        adj.setdefault(w.b, []).append((i, False))
    return adj


def plan_walk(
    net: RoadNetwork,
    adj,
    rng: np.random.Generator,
    walkway: int,
    frac: float,
    forward: bool,
    min_length_m: float,
    cfg: PedestrianConfig,
) -> tuple[np.ndarray, list[tuple[float, int, int]]]:
    """Path points from a spot on ``walkway`` for about ``min_length_m``, and its crosswalk wait points."""
    w = net.walkways[walkway]
    pts = w.points if forward else w.points[::-1]
    s = arc_length(pts)
    k = int(np.searchsorted(s, frac * s[-1]))
    parts, waits, total = [pts[k:]], [], float(s[-1] - s[min(k, len(s) - 1)])
    node, prev = (w.b if forward else w.a), walkway
    while total < min_length_m and len(parts) < 12:
        options = [(i, f) for i, f in adj.get(node, []) if i != prev]
        if not options:
            break
        cross = [o for o in options if net.walkways[o[0]].crosswalk >= 0]
        side = [o for o in options if net.walkways[o[0]].crosswalk < 0]
        pick = cross if cross and (not side or rng.random() < 0.45) else side
        i, f = pick[int(rng.integers(len(pick)))]
        ww = net.walkways[i]
        seg = ww.points if f else ww.points[::-1]
        if ww.crosswalk >= 0:
            waits.append((total, ww.node, ww.arm_group))
        parts.append(seg[1:])
        total += float(arc_length(seg)[-1])
        node, prev = (ww.b if f else ww.a), i
    path = np.concatenate(parts)
    if rng.random() < cfg.p_turn_back and total > 6.0:
        path = _turn_back(rng, path)
    return path, waits


def jaywalk_path(
    net: RoadNetwork, rng: np.random.Generator, pair: tuple[int, int, int], min_length_m: float
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray, int]]:
    """Walk a few metres along one sidewalk, cross the road straight (not at a crosswalk), walk on."""
    right, left, road = pair
    a_pts, b_pts = net.walkways[right].points, net.walkways[left].points
    if rng.random() < 0.5:
        a_pts, b_pts = b_pts, a_pts
    k = int(rng.integers(3, max(4, len(a_pts) - 3)))
    start = a_pts[max(0, k - int(rng.uniform(2, 8))) : k + 1]
    j = int(np.argmin(np.hypot(*(b_pts - a_pts[k]).T)))
    step = 1 if rng.random() < 0.5 else -1
    end = b_pts[j::step][: max(2, int(min_length_m))]
    cross = np.linspace(a_pts[k], b_pts[j], max(3, int(np.hypot(*(b_pts[j] - a_pts[k])) / 0.5)))
    return np.concatenate([start, cross[1:-1], end]), (a_pts[k], b_pts[j], road)


def _turn_back(rng: np.random.Generator, path: np.ndarray) -> np.ndarray:
    """Walk part of the way, turn round in a small loop and walk back beside the way out."""
    s = arc_length(path)
    cut = int(np.searchsorted(s, rng.uniform(2.0, s[-1] * 0.7)))
    out = path[: cut + 1]
    t = tangents(out)[-1]
    n = np.array([-t[1], t[0]]) * float(rng.choice([-0.7, 0.7]))
    ang = np.linspace(0, np.pi, 7)[1:-1]
    loop = out[-1] + n / 2 * (1 - np.cos(ang))[:, None] + 0.35 * t * np.sin(ang)[:, None]
    return np.concatenate([out, loop, (out + n)[::-1]])


def finish_walk(path: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Resample a walk every DS_M and round its corners (people do not turn on the spot).

    Returns points (M, 2), heading (M,) and curvature (M,).
    """
    s = arc_length(path)
    keep = np.concatenate([[True], np.diff(s) > 1e-6])
    path, s = path[keep], s[keep]
    if len(path) < 2:
        return np.repeat(path[:1], 2, axis=0), np.zeros(2), np.zeros(2)
    m = max(2, int(s[-1] / DS_M) + 1)
    si = np.arange(m) * DS_M
    xy = np.column_stack([np.interp(si, s, path[:, 0]), np.interp(si, s, path[:, 1])])
    if m > 2 * SMOOTH + 1:
        kernel = np.ones(2 * SMOOTH + 1) / (2 * SMOOTH + 1)
        padded = np.pad(xy, ((SMOOTH, SMOOTH), (0, 0)), mode="reflect", reflect_type="odd")
        xy = np.column_stack([np.convolve(padded[:, c], kernel, mode="valid") for c in range(2)])
    t = tangents(xy)
    head = np.unwrap(np.arctan2(t[:, 1], t[:, 0]))
    curv = np.gradient(head, DS_M)
    return xy, head, curv


def crossing_allowed(plans: dict[int, SignalPlan], times_s: np.ndarray) -> dict[tuple[int, int], np.ndarray]:
    """(node, group) -> (T,) bool: a pedestrian may start across an arm of that group (its traffic has red)."""
    out = {}
    for node, plan in plans.items():
        phases = plan.phases_at(times_s)
        for g in sorted({p[2] for p in plan.phases}):
            table = np.array([plan.state(k, g, "straight") == STOP for k in range(len(plan.phases))])
            out[(node, g)] = table[phases]
    return out


def simulate_walkers(
    plans: list[WalkPlan], times_s: np.ndarray, allowed, rng: np.random.Generator, wander_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (T, P, 2), headings (T, P), speeds (T, P) of every walker at every time."""
    n, steps, dt = len(plans), len(times_s), float(times_s[1] - times_s[0])
    if n == 0:
        return np.zeros((steps, 0, 2)), np.zeros((steps, 0)), np.zeros((steps, 0))
    m = np.array([len(p.xy) for p in plans])
    pts, head, curv = np.zeros((n, m.max(), 2)), np.zeros((n, m.max())), np.zeros((n, m.max()))
    for i, p in enumerate(plans):
        pts[i, : m[i]], head[i, : m[i]], curv[i, : m[i]] = p.xy, p.heading, p.curvature
        pts[i, m[i] :], head[i, m[i] :] = p.xy[-1], p.heading[-1]
    length = (m - 1) * DS_M
    cap = _turn_speed_cap(curv, TURN_ACCEL_MPS2, 0.8)
    standing = np.array([p.standing for p in plans])
    v_des = np.where(standing, 0.0, [p.speed_mps for p in plans])
    pause = np.array([p.pause for p in plans])
    wait_s, wait_key, table = _wait_tables(plans, allowed, steps)
    s = np.zeros(n)
    v = v_des * rng.uniform(0.7, 1.0, n)
    ar = np.arange(n)
    out_s, out_v = np.zeros((steps, n)), np.zeros((steps, n))
    for ti, t in enumerate(times_s):
        out_s[ti], out_v[ti] = s, v
        target = np.where((pause[:, 0] <= t) & (t < pause[:, 1]), 0.0, v_des)
        ahead = wait_s + 0.5 >= s[:, None]
        first = np.argmax(ahead, axis=1)
        gap = wait_s[ar, first] - s
        held = ahead[ar, first] & ~table[wait_key[ar, first], ti] & (gap > 0.3)
        target = np.minimum(target, np.where(held, np.sqrt(1.6 * np.maximum(gap - 0.2, 0.0)), np.inf))
        k = np.minimum((s / DS_M).astype(np.int64), m - 1)
        target = np.minimum(target, cap[ar, k])
        target = np.where(s >= length - 0.1, 0.0, target)
        v = np.clip(v + np.clip((target - v) / 0.6, -1.5, 1.2) * dt, 0.0, None)
        s = np.minimum(s + v * dt, length)
    k = np.minimum((out_s / DS_M).astype(np.int64), m - 1)  # (T, P)
    k1 = np.minimum(k + 1, m - 1)
    frac = ((out_s - k * DS_M) / DS_M)[..., None]
    xy = pts[ar, k] * (1 - frac) + pts[ar, k1] * frac
    h = head[ar, k]
    wob = _wobble(rng, steps, n, dt, wander_m) * ~standing
    lateral = np.array([p.lateral_m for p in plans]) + wob
    lateral = lateral / (1.0 + 2.0 * np.abs(curv[ar, k]) * np.abs(lateral))  # side by side, but not around hairpins
    xy += lateral[..., None] * np.stack([-np.sin(h), np.cos(h)], axis=-1)
    return xy, h, out_v


def _turn_speed_cap(curv: np.ndarray, lat_mps2: float, decel_mps2: float) -> np.ndarray:
    """(P, M) walking speed limit per path sample from its curvature, lowered ahead of tight turns so that a
    walker slowing at ``decel_mps2`` gets round them."""
    cap = np.sqrt(lat_mps2 / np.maximum(np.abs(curv), 1e-3))
    s = np.arange(cap.shape[1]) * DS_M
    a = cap**2 + 2.0 * decel_mps2 * s[None, :]
    env = np.minimum.accumulate(a[:, ::-1], axis=1)[:, ::-1] - 2.0 * decel_mps2 * s[None, :]
    return np.sqrt(np.maximum(env, 0.0))


def _wobble(rng: np.random.Generator, steps: int, n: int, dt: float, sigma_m: float, tau_s: float = 4.0) -> np.ndarray:
    """(T, P) a slow Ornstein-Uhlenbeck sideways drift, standard deviation sigma_m."""
    a = np.exp(-dt / tau_s)
    e = rng.standard_normal((steps, n)) * sigma_m * np.sqrt(1 - a * a)
    out = np.zeros((steps, n))
    out[0] = rng.normal(0.0, sigma_m, n)
    for t in range(1, steps):
        out[t] = a * out[t - 1] + e[t]
    return out


def _wait_tables(plans: list[WalkPlan], allowed, steps: int):
    """Padded crosswalk waits: path s (P, W), key (P, W) into table (G + 1, T) of 'may start crossing'."""
    keys = list(allowed)
    table = np.ones((len(keys) + 1, steps), dtype=bool)
    for g, key in enumerate(keys):
        table[g] = allowed[key]
    width = max([len(p.waits) for p in plans] + [1])
    ws = np.full((len(plans), width), np.inf)
    wk = np.full((len(plans), width), len(keys))
    index = {key: g for g, key in enumerate(keys)}
    for i, p in enumerate(plans):
        for j, (s, node, group) in enumerate(p.waits):
            ws[i, j] = s
            wk[i, j] = index.get((int(node), int(group)), len(keys))
    return ws, wk, table
