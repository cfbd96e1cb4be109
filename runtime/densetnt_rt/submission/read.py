"""Reading ``densetnt.predictions/1`` JSON lines back for a submission, with one-line errors naming the file, the
line and the field."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from densetnt_rt.errors import InputError
from densetnt_rt.predictions import PREDICTIONS_FORMAT

CHALLENGE_MAX_MODES = 6  # both challenges score at most six modes per object


@dataclass(frozen=True)
class ScenarioPredictions:
    """One scenario's predictions: per target, its track id, probabilities (K,) and trajectories (K, T, 2)
    float64 (world frame, 10 Hz, from one step after the current one). ``models``: the provenance of each bundle
    (``model`` of the line)."""

    scenario_id: str
    track_ids: tuple[str, ...]
    probabilities: tuple[np.ndarray, ...]
    trajectories: tuple[np.ndarray, ...]
    models: dict


def read_predictions(path: str | Path) -> list[ScenarioPredictions]:
    """Every line of a predictions file, checked: the format, and per target modes with a probability and a
    trajectory of (T, 2) finite numbers, the same T for every mode."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise InputError(str(path), "", f"cannot read file ({e.strerror or e})") from None
    out = [_scenario(line, str(path), n) for n, line in enumerate(text.splitlines(), 1) if line.strip()]
    if not out:
        raise InputError(str(path), "", "no predictions (empty file)")
    return out


def _scenario(line: str, name: str, n: int) -> ScenarioPredictions:
    try:
        doc = json.loads(line)
    except json.JSONDecodeError as e:
        raise InputError(name, f"line {n}", f"invalid JSON ({e.msg} at column {e.colno})") from None
    if not isinstance(doc, dict) or doc.get("format") != PREDICTIONS_FORMAT:
        raise InputError(name, f"line {n}: format", f"expected {PREDICTIONS_FORMAT!r}")
    sid = doc.get("scenario_id")
    if not isinstance(sid, str) or not sid:
        raise InputError(name, f"line {n}: scenario_id", "missing or not a string")
    ids, probs, trajs = [], [], []
    for i, p in enumerate(doc.get("predictions") or []):
        where = f"line {n}: predictions[{i}]"
        tid = p.get("track_id") if isinstance(p, dict) else None
        if not isinstance(tid, str) or not tid:
            raise InputError(name, f"{where}.track_id", "missing track id")
        modes = p.get("modes")
        if not isinstance(modes, list) or not modes:
            raise InputError(name, f"{where}.modes", "no modes")
        try:
            prob = np.array([float(m["probability"]) for m in modes])
            traj = np.array([m["trajectory"] for m in modes], dtype=np.float64)
        except (KeyError, TypeError, ValueError):
            raise InputError(
                name,
                f"{where}.modes",
                "each mode needs a probability and a trajectory of [x, y] points, the same number for every mode",
            ) from None
        if traj.ndim != 3 or traj.shape[2] != 2 or not np.isfinite(traj).all() or not np.isfinite(prob).all():
            raise InputError(name, f"{where}.modes", "trajectories must be finite [x, y] points")
        ids.append(tid)
        probs.append(prob)
        trajs.append(traj)
    return ScenarioPredictions(sid, tuple(ids), tuple(probs), tuple(trajs), dict(doc.get("model") or {}))
