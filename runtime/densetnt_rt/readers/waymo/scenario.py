"""A Waymo ``ScenarioRaw`` proto -> :class:`~densetnt_rt.scene.model.Scene` (``source="waymo"``).

- ``dt_s`` is the mean step of ``timestamps_seconds`` rounded to the millisecond (recorded timestamps jitter
  by tens of microseconds around 10 Hz); ``current_index`` is ``current_time_index``.
- Tracks: ids as strings; ``TYPE_UNSET`` and ``TYPE_OTHER`` become ``"other"``. States are
  ``[x, y, heading, vx, vy, valid]`` (z is dropped); invalid steps are all zeros. ``length_m``/``width_m``
  are the medians over the valid observed steps (``<= current_index``) with a positive size, else over all
  valid steps with one, else :data:`DEFAULT_SIZE_M` of the type (counted as ``tracks_with_default_size``).
- Targets are ``tracks_to_predict`` in file order, ``sdc`` is the track at ``sdc_track_index``.
- The map: see :mod:`densetnt_rt.readers.waymo.map_features`.
- Signals are the ``dynamic_map_states`` entry at ``current_index`` (none when the file has fewer entries),
  the state names lowercased without ``LANE_STATE_`` (``"arrow_stop"``), lane ids as in the file.
"""

from __future__ import annotations

import warnings
from itertools import chain
from typing import Any, Final

import numpy as np

from densetnt_rt.readers.waymo.dropped import Dropped
from densetnt_rt.readers.waymo.map_features import convert_map
from densetnt_rt.readers.waymo.proto import CLASSES, Where, enum_names
from densetnt_rt.readers.waymo.wire import BadRecord, decode_records
from densetnt_rt.scene.model import Scene, SignalState, Track

OBJECT_TYPES: Final = {0: "other", 1: "vehicle", 2: "pedestrian", 3: "cyclist", 4: "other"}
DEFAULT_SIZE_M: Final = {"vehicle": (4.7, 2.0), "pedestrian": (0.7, 0.7), "cyclist": (1.8, 0.7), "other": (1.0, 1.0)}
SIGNAL_NAMES: Final = {
    k: v.removeprefix("LANE_STATE_").lower() for k, v in enum_names("TrafficSignalLaneState.State").items()
}
# ObjectState fields decoded per step, in this column order: the scene's six state columns, then the size.
STATE_FIELDS: Final = ("center_x", "center_y", "heading", "velocity_x", "velocity_y", "valid", "length", "width")


def scenario_to_scene(scenario: Any, name: str, record: int) -> tuple[Scene, Dropped]:
    """Convert one decoded ``ScenarioRaw``; problems that make a scene invalid raise InputError."""
    w = Where(name, record)
    dropped = Dropped()
    if not scenario.scenario_id:
        w.fail("scenario_id", "missing")
    dt_s, num_steps = _timing(scenario, w)
    current = scenario.current_time_index
    if current >= num_steps:
        w.fail("current_time_index", f"{current} but the scenario has {num_steps} steps")
    tracks = _tracks(scenario, num_steps, current, w, dropped)
    sdc = None
    if scenario.HasField("sdc_track_index"):
        if not 0 <= scenario.sdc_track_index < len(tracks):
            w.fail("sdc_track_index", f"{scenario.sdc_track_index} is not a track index (0..{len(tracks) - 1})")
        sdc = tracks[scenario.sdc_track_index].id
    scene = Scene(
        scenario_id=scenario.scenario_id,
        dt_s=dt_s,
        current_index=current,
        tracks=tracks,
        targets=_targets(scenario, tracks, current, w),
        map=convert_map(scenario, w, dropped),
        sdc=sdc,
        signals=_signals(scenario, current, w),
        source="waymo",
    )
    return scene, dropped


def _timing(scenario: Any, w: Where) -> tuple[float, int]:
    """(dt_s, number of steps)."""
    ts = np.asarray(scenario.timestamps_seconds, dtype=np.float64)
    if len(ts) < 2:
        w.fail("timestamps_seconds", f"need at least 2 timestamps to derive dt_s, got {len(ts)}")
    if not np.isfinite(ts).all() or (np.diff(ts) <= 0).any():
        w.fail("timestamps_seconds", "must be finite and increasing")
    dt_s = round(float(ts[-1] - ts[0]) / (len(ts) - 1), 3)
    if dt_s <= 0:
        w.fail("timestamps_seconds", f"mean step {float(ts[-1] - ts[0]) / (len(ts) - 1)} s rounds to 0 ms")
    return dt_s, len(ts)


def _tracks(scenario: Any, num_steps: int, current: int, w: Where, dropped: Dropped) -> tuple[Track, ...]:
    n = len(scenario.tracks)
    if n == 0:
        w.fail("tracks", "the scenario has no tracks")
    for k, tr in enumerate(scenario.tracks):
        if len(tr.states) != num_steps:
            w.fail(f"tracks[{k}].states", f"{len(tr.states)} states but {num_steps} timestamps")
    try:
        flat = decode_records(
            list(chain.from_iterable(tr.states for tr in scenario.tracks)), CLASSES["ObjectState"], STATE_FIELDS
        )
    except BadRecord as e:
        k, t = divmod(e.index, num_steps)
        w.fail(f"tracks[{k}].states[{t}]", "corrupt state (not a valid ObjectState)")
    arr = flat.reshape(n, num_steps, len(STATE_FIELDS))  # (N, T, 8)
    valid = arr[..., 5] > 0.5
    bad = valid & ~np.isfinite(arr[..., :5]).all(axis=-1)
    if bad.any():
        k, t = np.argwhere(bad)[0]
        w.fail(f"tracks[{k}].states[{t}]", "non-finite position, heading or velocity in a valid state")
    states = np.where(valid[..., None], arr[..., :6], 0.0)  # (N, T, 6)
    states[..., 5] = valid
    types = [OBJECT_TYPES.get(tr.object_type, "other") for tr in scenario.tracks]
    sizes = _sizes(arr[..., 6:], valid, current, types, dropped)
    ids = [str(tr.id) for tr in scenario.tracks]
    if len(set(ids)) != n:
        w.fail("tracks", f"duplicate track id {next(i for i in ids if ids.count(i) > 1)}")
    return tuple(
        Track(id=ids[k], type=types[k], length_m=float(sizes[k, 0]), width_m=float(sizes[k, 1]), states=states[k])
        for k in range(n)
    )


def _sizes(size: np.ndarray, valid: np.ndarray, current: int, types: list[str], dropped: Dropped) -> np.ndarray:
    """(N, 2) float64 length and width per track from ``size`` (N, T, 2) and ``valid`` (N, T) bool."""
    ok = valid & (size > 0).all(axis=-1) & np.isfinite(size).all(axis=-1)
    observed = ok.copy()
    observed[:, current + 1 :] = False
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN rows: replaced below
        med_observed = np.nanmedian(np.where(observed[..., None], size, np.nan), axis=1)
        med_all = np.nanmedian(np.where(ok[..., None], size, np.nan), axis=1)
    out = np.where(observed.any(axis=1)[:, None], med_observed, med_all)
    none = np.flatnonzero(~ok.any(axis=1))
    for k in none:
        out[k] = DEFAULT_SIZE_M[types[k]]
    dropped.count("tracks_with_default_size", len(none))
    return out


def _targets(scenario: Any, tracks: tuple[Track, ...], current: int, w: Where) -> tuple[str, ...]:
    targets: list[str] = []
    for i, tp in enumerate(scenario.tracks_to_predict):
        where = f"tracks_to_predict[{i}]"
        if not 0 <= tp.track_index < len(tracks):
            w.fail(where, f"track_index {tp.track_index} is not a track index (0..{len(tracks) - 1})")
        track = tracks[tp.track_index]
        if not track.valid[current]:
            w.fail(where, f"track {track.id} has no valid state at current_index {current}")
        if track.id in targets:
            w.fail(where, f"track {track.id} is listed twice")
        targets.append(track.id)
    if not targets:
        w.fail("tracks_to_predict", "empty: a scene needs at least one target")
    return tuple(targets)


def _signals(scenario: Any, current: int, w: Where) -> tuple[SignalState, ...]:
    if current >= len(scenario.dynamic_map_states):
        return ()
    out = []
    for i, s in enumerate(scenario.dynamic_map_states[current].lane_states):
        stop = np.array([s.stop_point.x, s.stop_point.y]) if s.HasField("stop_point") else None
        if stop is not None and not np.isfinite(stop).all():
            w.fail(f"dynamic_map_states[{current}].lane_states[{i}].stop_point", "non-finite map point")
        out.append(SignalState(lane=str(s.lane), state=SIGNAL_NAMES.get(s.state, "unknown"), stop_point=stop))
    return tuple(out)
