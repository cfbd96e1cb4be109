"""Choosing the agents to predict, like Waymo's tracks_to_predict: up to 8 interesting agents near the SDC."""

from __future__ import annotations

import numpy as np

from densetnt.synth.config import TARGET_TYPES, TargetConfig
from densetnt_rt.scene import Track


def target_scores(
    tracks: list[Track], current: int, sdc: str | None, cfg: TargetConfig, static: set[str] = frozenset()
) -> np.ndarray:
    """(N,) selection weight per track; 0 for tracks that cannot be targets (and for ``static`` ones)."""
    sdc_xy = next((t.states[current, :2] for t in tracks if t.id == sdc), None)
    out = np.zeros(len(tracks))
    for i, t in enumerate(tracks):
        if t.id == sdc or t.id in static or t.type not in TARGET_TYPES or not t.valid[current]:
            continue
        if sdc_xy is not None and np.hypot(*(t.states[current, :2] - sdc_xy)) > cfg.max_distance_m:
            continue
        future = t.valid[current + 1 :]
        frac = float(future.mean()) if len(future) else 0.0
        if frac < cfg.min_future_valid:
            continue
        xy = t.states[t.valid, :2]
        travel = float(np.hypot(*(xy[-1] - xy[0]))) if len(xy) > 1 else 0.0
        moving = travel > 2.0 or np.hypot(*t.states[current, 3:5]) > 1.0
        w = cfg.type_weights.get(t.type, 0.0)
        w *= 1.0 if moving else cfg.p_stationary
        w *= 1.0 if frac == 1.0 else cfg.p_partial_future
        out[i] = w
    return out


def choose_targets(
    rng: np.random.Generator,
    tracks: list[Track],
    current: int,
    sdc: str | None,
    cfg: TargetConfig,
    must_type: str | None = None,
    static: set[str] = frozenset(),
) -> tuple[str, ...]:
    """Up to ``cfg.max_targets`` ids, sampled by weight without replacement; with ``must_type`` the first is
    the best candidate of that type. Empty when no track qualifies (or none of ``must_type``)."""
    w = target_scores(tracks, current, sdc, cfg, static)
    chosen: list[int] = []
    if must_type is not None:
        typed = [i for i, t in enumerate(tracks) if t.type == must_type and w[i] > 0]
        if not typed:
            return ()
        chosen.append(max(typed, key=lambda i: (w[i], rng.random())))
    keys = np.where(w > 0, np.log(np.maximum(w, 1e-12)) + rng.gumbel(size=len(w)), -np.inf)
    for i in np.argsort(-keys):
        if len(chosen) >= cfg.max_targets or not np.isfinite(keys[i]):
            break
        if i not in chosen:
            chosen.append(int(i))
    return tuple(tracks[i].id for i in chosen)
