"""What a tracker on the self-driving car reports: a sensor range, late detections, brief dropouts and
temporally correlated noise on position, heading and velocity."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt.synth.config import ObserveConfig
from densetnt_rt.scene import Track


@dataclass
class Truth:
    """One agent's true motion over the T recorded steps. xy, vel: (T, 2); heading: (T,); alive: (T,) bool."""

    id: str
    type: str
    length_m: float
    width_m: float
    xy: np.ndarray
    heading: np.ndarray
    vel: np.ndarray
    alive: np.ndarray
    parked: bool = False


def ar1(rng: np.random.Generator, steps: int, sigma: np.ndarray, rho: float, dims: int) -> np.ndarray:
    """(steps, N, dims) stationary AR(1) noise, standard deviation sigma (N,), lag-1 correlation rho."""
    sigma = np.asarray(sigma, dtype=np.float64)[None, :, None]
    e = rng.standard_normal((steps, sigma.shape[1], dims)) * sigma
    out = np.empty_like(e)
    out[0] = e[0]
    c = np.sqrt(1.0 - rho * rho)
    for t in range(1, steps):
        out[t] = rho * out[t - 1] + c * e[t]
    return out


def visibility(rng: np.random.Generator, cfg: ObserveConfig, truth: list[Truth], sdc: int) -> np.ndarray:
    """(N, T) bool: alive, within sensor range of the SDC (with hysteresis), minus dropouts."""
    steps = cfg.num_steps
    sdc_xy = truth[sdc].xy
    range_m = float(rng.uniform(*cfg.range_m))
    dist = np.stack([np.hypot(*(t.xy - sdc_xy).T) for t in truth])  # (N, T)
    alive = np.stack([t.alive for t in truth])
    seen = alive & (dist < range_m)
    # hysteresis: once seen, keep a track until it is 8% beyond the range
    keep = alive & (dist < range_m * 1.08)
    seen = seen | (keep & np.maximum.accumulate(seen, axis=1))
    for i in range(len(truth)):
        if i == sdc:
            continue
        if rng.random() < cfg.p_dropout_per_track:
            for _ in range(int(rng.integers(1, 3))):
                a = int(rng.integers(0, steps))
                seen[i, a : a + int(rng.integers(cfg.dropout_steps[0], cfg.dropout_steps[1] + 1))] = False
        if rng.random() < cfg.p_late_appearance:
            seen[i, : int(rng.integers(1, steps // 2))] = False
        _occlude(rng, cfg, seen[i], dist[i] / cfg.occlusion_reference_m)
    seen[sdc] = True
    return seen


def _occlude(rng: np.random.Generator, cfg: ObserveConfig, seen: np.ndarray, rel_dist: np.ndarray) -> None:
    """Hide a track for a while now and then, more often the farther it is (in place on ``seen`` (T,))."""
    weight = np.clip(rel_dist, 0.0, 1.5) ** 2 + 0.05
    expected = cfg.occlusions_per_min / 60.0 * len(seen) * cfg.dt_s * float(weight.mean()) * 2.0
    for _ in range(int(rng.poisson(expected))):
        start = int(rng.choice(len(seen), p=weight / weight.sum()))
        seen[start : start + int(rng.uniform(*cfg.occlusion_s) / cfg.dt_s)] = False


def observed_tracks(rng: np.random.Generator, cfg: ObserveConfig, truth: list[Truth], seen: np.ndarray) -> list[Track]:
    """Noisy (T, 6) states for every agent seen at least once; unseen steps are zeros with valid 0."""
    steps, n, rho = cfg.num_steps, len(truth), cfg.noise_correlation
    ped = np.array([t.type == "pedestrian" for t in truth])
    parked = np.array([t.parked for t in truth])
    pos_sigma = rng.uniform(*cfg.position_noise_m, n) * np.where(parked, 0.5, 1.0)
    head_sigma = np.where(
        ped, rng.uniform(*cfg.pedestrian_heading_noise_rad, n), rng.uniform(*cfg.heading_noise_rad, n)
    )
    vel_sigma = rng.uniform(*cfg.velocity_noise_mps, n) * ~parked
    pos, head, vel = (
        ar1(rng, steps, pos_sigma, rho, 2),
        ar1(rng, steps, head_sigma, rho, 1),
        ar1(rng, steps, vel_sigma, rho, 2),
    )
    out = []
    for i, t in enumerate(truth):
        if not seen[i].any():
            continue
        states = np.empty((steps, 6))
        states[:, 0:2] = t.xy + pos[:, i]
        states[:, 2] = np.angle(np.exp(1j * (t.heading + head[:, i, 0])))
        states[:, 3:5] = t.vel + vel[:, i]
        states[:, 5] = 1.0
        states[~seen[i]] = 0.0
        out.append(Track(t.id, t.type, t.length_m, t.width_m, states))
    return out
