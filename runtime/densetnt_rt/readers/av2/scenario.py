"""One Argoverse 2 scenario folder (``scenario_<id>.parquet`` + ``log_map_archive_<id>.json``) -> :class:`Scene`.

Targets are the focal track, then every scored track (object_category 2) with a valid state at the current
step; scored tracks without one are listed in :attr:`Av2Conversion.excluded_scored`, never dropped silently.
AV2 has no object sizes: each track gets the documented default of its AV2 object type.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np

from densetnt_rt.errors import InputError
from densetnt_rt.readers.av2.map_json import read_map
from densetnt_rt.readers.av2.parquet_tracks import TrackTable, read_tracks
from densetnt_rt.readers.inputs import AV2_PREFIX
from densetnt_rt.scene.model import VALID, Scene, Track

SOURCE: Final = "av2"
AV_TRACK_ID: Final = "AV"
PARQUET_PREFIX: Final = AV2_PREFIX
MAP_PREFIX: Final = "log_map_archive_"
SCORED: Final = 2
FOCAL: Final = 3

AGENT_TYPE: Final = {
    "vehicle": "vehicle",
    "bus": "vehicle",
    "pedestrian": "pedestrian",
    "cyclist": "cyclist",
    "motorcyclist": "cyclist",
}  # every other AV2 type (riderless_bicycle, static, background, construction, unknown, ...) is "other"

# (length_m, width_m) by AV2 object type; AV2 records no sizes.
DEFAULT_SIZE_M: Final = {
    "vehicle": (4.5, 2.0),
    "bus": (12.0, 2.5),
    "pedestrian": (0.5, 0.5),
    "cyclist": (2.0, 0.7),
    "motorcyclist": (2.2, 0.8),
}
OTHER_SIZE_M: Final = (1.0, 1.0)


@dataclass(frozen=True)
class Av2Conversion:
    """A converted scenario and the scored track ids left out of its targets (no valid current state)."""

    scene: Scene
    excluded_scored: tuple[str, ...]


def scenario_files(folder: Path) -> tuple[Path, Path]:
    """(parquet, map JSON) of a scenario folder; InputError when either is missing."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(str(folder), "", "not a scenario folder (no such directory)")
    parquets = sorted(folder.glob(f"{PARQUET_PREFIX}*.parquet"))
    if len(parquets) != 1:
        found = "none" if not parquets else ", ".join(p.name for p in parquets)
        raise InputError(str(folder), "", f"expected one {PARQUET_PREFIX}<id>.parquet, found {found}")
    scenario_id = parquets[0].name[len(PARQUET_PREFIX) : -len(".parquet")]
    map_path = folder / f"{MAP_PREFIX}{scenario_id}.json"
    if not map_path.is_file():
        raise InputError(str(map_path), "", "map file not found")
    return parquets[0], map_path


def convert_scenario(folder: Path) -> Av2Conversion:
    """Read one scenario folder into a :class:`Scene` (source ``"av2"``, ground truth included)."""
    parquet_path, map_path = scenario_files(folder)
    table = read_tracks(parquet_path)
    file_id = parquet_path.name[len(PARQUET_PREFIX) : -len(".parquet")]
    if table.scenario_id != file_id:
        raise InputError(str(parquet_path), "scenario_id", f"{table.scenario_id!r} does not match the file name")
    targets, excluded = _targets(parquet_path, table)
    scene = Scene(
        scenario_id=table.scenario_id,
        dt_s=table.dt_s,
        current_index=table.current_index,
        tracks=_tracks(table),
        targets=targets,
        map=read_map(map_path),
        sdc=AV_TRACK_ID if AV_TRACK_ID in table.track_ids else None,
        source=SOURCE,
    )
    return Av2Conversion(scene=scene, excluded_scored=excluded)


def _tracks(table: TrackTable) -> tuple[Track, ...]:
    tracks = []
    for i, (track_id, av2_type) in enumerate(zip(table.track_ids, table.object_types)):
        length_m, width_m = DEFAULT_SIZE_M.get(av2_type, OTHER_SIZE_M)
        tracks.append(
            Track(
                id=track_id,
                type=AGENT_TYPE.get(av2_type, "other"),
                length_m=length_m,
                width_m=width_m,
                states=table.states[i],
            )
        )
    return tuple(tracks)


def _targets(path: Path, table: TrackTable) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(targets, excluded scored ids): focal first, then scored tracks valid at the current step."""
    ids = table.track_ids
    focal = table.focal_track_id
    if focal not in ids:
        raise InputError(str(path), "focal_track_id", f"{focal!r} is not the id of a track")
    valid_now = table.states[:, table.current_index, VALID] > 0.5  # (N,) bool
    if not valid_now[ids.index(focal)]:
        raise InputError(
            str(path), "focal_track_id", f"track {focal!r} has no row at the current timestep {table.current_index}"
        )
    scored = np.flatnonzero((table.categories == SCORED) & (np.asarray(ids) != focal))
    targets = (focal,) + tuple(ids[i] for i in scored if valid_now[i])
    excluded = tuple(ids[i] for i in scored if not valid_now[i])
    return targets, excluded
