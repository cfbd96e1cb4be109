"""A scene's observed past at another rate: a tracker at 5, 15 or 20 Hz predicted by a model trained at 10 Hz.

Only the observed steps are resampled (prediction never reads the future). Each new step lies at a whole number of
the model's steps before "now"; its state is interpolated linearly between the two source steps around it when both
are valid and adjacent (no gap bridged, nothing extrapolated), else the step is not observed. Headings are
interpolated along the shorter arc. The current step is the source's current step, unchanged.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from densetnt_rt.scene.model import HEADING, VALID, Scene, Track


def resample_observed(scene: Scene, dt_s: float) -> Scene:
    """``scene``'s observed steps at a step of ``dt_s``: as many steps as fit in its observed time span, the last
    of them the current one (so ``current_index`` = steps - 1 and no future states)."""
    span_s = scene.current_index * scene.dt_s
    steps = int(np.floor(span_s / dt_s + 1e-9)) + 1
    # source position (in source steps) of each new step, the current step last
    at = scene.current_index - (steps - 1 - np.arange(steps)) * (dt_s / scene.dt_s)
    tracks = tuple(replace(t, states=_resample_states(t, scene.current_index, at)) for t in scene.tracks)
    return replace(scene, dt_s=dt_s, current_index=steps - 1, tracks=tracks)


def _resample_states(track: Track, current: int, at: np.ndarray) -> np.ndarray:
    """(N, 6) float64 the track's states at the fractional source steps ``at`` (N,) float64, all <= current."""
    states = track.states[: current + 1]
    lo = np.clip(np.floor(at + 1e-9).astype(np.int64), 0, current)
    hi = np.minimum(lo + 1, current)
    w = np.clip(at - lo, 0.0, 1.0)[:, None]
    exact = w[:, 0] < 1e-9
    valid = states[lo, VALID] > 0.5
    valid &= exact | (states[hi, VALID] > 0.5)
    out = (1.0 - w) * states[lo] + w * states[hi]
    turn = np.angle(np.exp(1j * (states[hi, HEADING] - states[lo, HEADING])))  # shorter arc, in (-pi, pi]
    out[:, HEADING] = np.angle(np.exp(1j * (states[lo, HEADING] + w[:, 0] * turn)))
    out[exact] = states[lo[exact]]
    out[:, VALID] = valid.astype(np.float64)
    out[~valid, :VALID] = 0.0
    return out
