"""Value checks of an in-memory :class:`Scene` (what readers produce) with the same limits as the loader."""

from __future__ import annotations

import numpy as np

from densetnt_rt.errors import InputError
from densetnt_rt.scene.model import Scene
from densetnt_rt.scene.validate import COORD_LIMIT_M, HEADING_LIMIT_RAD, SIZE_LIMIT_M, SPEED_LIMIT_MPS

STATE_LIMITS = np.array([COORD_LIMIT_M, COORD_LIMIT_M, HEADING_LIMIT_RAD, SPEED_LIMIT_MPS, SPEED_LIMIT_MPS, 1.0])


def _bad(arr: np.ndarray, limits: np.ndarray | float) -> tuple[int, int] | None:
    ok = np.isfinite(arr) & (np.abs(arr) <= limits)
    if ok.all():
        return None
    r, c = np.argwhere(~ok)[0]
    return int(r), int(c)


def check_scene_values(scene: Scene, name: str, record: str = "") -> None:
    """Raise InputError naming ``name`` (and ``record``) for the first non-finite or implausible number of a valid
    state, a box size or a map point. Invalid states are not checked (their numbers are ignored)."""
    where = f"{record}: " if record else ""
    for i, t in enumerate(scene.tracks):
        rows = np.flatnonzero(t.valid)
        bad = _bad(t.states[rows], STATE_LIMITS)
        if bad:
            r, c = bad
            raise InputError(
                name,
                f"{where}tracks[{i}] (id {t.id}).states[{rows[r]}][{c}]",
                f"implausible value {t.states[rows[r], c]:g}",
            )
        for field, v in (("length_m", t.length_m), ("width_m", t.width_m)):
            if not (np.isfinite(v) and 0 < v <= SIZE_LIMIT_M):
                raise InputError(name, f"{where}tracks[{i}] (id {t.id}).{field}", f"implausible box size {v:g}")
    m = scene.map
    groups = (
        ("lanes", [l.centerline for l in m.lanes]),
        ("road_lines", [p.points for p in m.road_lines]),
        ("road_edges", [p.points for p in m.road_edges]),
        ("crosswalks", [p.points for p in m.crosswalks]),
        ("drivable_areas", [p.points for p in m.drivable_areas]),
        ("driveways", [p.points for p in m.driveways]),
    )
    for group, arrays in groups:
        for i, pts in enumerate(arrays):
            bad = _bad(pts, COORD_LIMIT_M)
            if bad:
                raise InputError(
                    name, f"{where}map.{group}[{i}][{bad[0]}][{bad[1]}]", f"implausible coordinate {pts[bad]:g}"
                )
