"""Where the real recorded scenes are and how they are split: one place for training, export checks and benchmarks.

The real scenes live outside the repository (their licences are non-commercial): ``$DENSETNT_REAL_DATA`` when
set, otherwise ``../shared/data`` beside the checkout. Sets (each a list of files or scenario folders):

- ``waymo``: the Waymo Open Motion fixtures (3 scenes, full maps); report only.
- ``waymo_gd_tune`` / ``waymo_gd_report``: the 56 GPUDrive/Nocturne Waymo scenes (geometry, few attributes),
  split once and for all by the SHA-256 of the file name: the 28 files with the smallest digests are the tune
  half (fine-tuning, model selection), the other 28 the report half (never tuned on; every figure reported).
- ``av2``: every Argoverse 2 scene (the motion-forecasting scenario and the sensor-log windows); report only.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from densetnt_rt.scene.model import VALID

ENV = "DENSETNT_REAL_DATA"
REPO = Path(__file__).resolve().parents[1]
REAL_SETS = ("waymo", "waymo_gd_report", "av2")  # the sets every real-scene figure is reported on
TUNE_SET = "waymo_gd_tune"


def real_data_location() -> Path:
    """Where the real scenes are looked for: ``$DENSETNT_REAL_DATA``, else ``../shared/data`` beside the checkout
    (the folder need not exist)."""
    return Path(os.environ[ENV]) if os.environ.get(ENV) else REPO.parent / "shared" / "data"


def real_data_root() -> Path | None:
    """The folder of real scenes, or None when there is none (tests skip, benchmarks leave the rows out)."""
    root = real_data_location()
    return root if root.is_dir() else None


def waymo_gd_split(folder: Path) -> tuple[list[Path], list[Path]]:
    """(tune, report) TFRecord files of ``folder``: sorted by SHA-256 of the file name, first half tune."""
    files = sorted(
        (p for p in folder.iterdir() if ".tfrecord" in p.name),
        key=lambda p: hashlib.sha256(p.name.encode()).hexdigest(),
    )
    half = len(files) // 2
    return files[:half], files[half:]


def real_set_files(name: str, root: Path | None = None) -> tuple[str, list[Path]]:
    """(reader, inputs) of one named set: reader is "waymo" or "av2"; inputs empty when the data is absent."""
    root = root or real_data_root()
    if root is None:
        return ("av2" if name == "av2" else "waymo"), []
    if name == "waymo":
        return "waymo", sorted((root / "waymo").glob("*.tfrecord*"))
    if name in ("waymo_gd_tune", "waymo_gd_report"):
        if not (root / "waymo_gd").is_dir():
            return "waymo", []
        tune, report = waymo_gd_split(root / "waymo_gd")
        return "waymo", tune if name == "waymo_gd_tune" else report
    if name == "av2":
        return "av2", sorted(
            p for d in ("av2", "av2_sensor") if (root / d).is_dir() for p in (root / d).iterdir() if p.is_dir()
        )
    raise ValueError(f"unknown real set {name!r}; expected one of {(*REAL_SETS, TUNE_SET)}")


def read_real_set(name: str, root: Path | None = None) -> list:
    """Scenes of one named set, read with the project's readers (empty list when the data is absent)."""
    reader, inputs = real_set_files(name, root)
    if not inputs:
        return []
    if reader == "waymo":
        from densetnt_rt.readers import waymo

        return [s for f in inputs for s in waymo.read_file(f)]
    from densetnt_rt.readers import av2

    return [s for f in av2.find_inputs(inputs) for s in av2.read_file(f)]


def with_moving_targets(scene, future_steps: int, min_travel_m: float = 2.0):
    """``scene`` with every track as a target that is valid now and over ``future_steps`` future steps and moves
    at least ``min_travel_m`` over the observed and future window (parked cars would dominate and teach nothing)."""
    c = scene.current_index
    targets = []
    for t in scene.tracks:
        window = t.states[: c + 1 + future_steps]
        if len(window) < c + 1 + future_steps or window[c:, VALID].min() < 0.5:
            continue
        xy = window[window[:, VALID] > 0.5, :2]
        if np.linalg.norm(xy.max(0) - xy.min(0)) >= min_travel_m:
            targets.append(t.id)
    return replace(scene, targets=tuple(targets))
