"""Argoverse 2 motion-forecasting reader (pyarrow + json, no ``av2`` package).

A scenario is a folder holding ``scenario_<id>.parquet`` and ``log_map_archive_<id>.json``; it becomes one
:class:`~densetnt_rt.scene.model.Scene` with ``source="av2"``, 110 steps at ``dt_s=0.1`` and
``current_index=49`` (derived from the ``observed`` column and checked).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterable, Iterator
from pathlib import Path

from densetnt_rt.errors import InputError
from densetnt_rt.readers.av2.scenario import PARQUET_PREFIX, Av2Conversion, convert_scenario, scenario_files
from densetnt_rt.scene.check import check_scene_values
from densetnt_rt.scene.model import Scene

__all__ = ["Av2Conversion", "convert_scenario", "find_inputs", "read_file"]

log = logging.getLogger(__name__)


def find_inputs(paths: Iterable[str | os.PathLike[str]]) -> list[Path]:
    """The scenario folders at or under ``paths``, sorted and without repeats.

    Each path is a scenario folder (one that contains ``scenario_*.parquet``), a tree of them, or a
    scenario parquet file (its folder is returned). A path that does not exist or holds no scenario is
    an InputError.
    """
    found: set[Path] = set()
    for p in map(Path, paths):
        if p.is_file() and p.name.startswith(PARQUET_PREFIX) and p.suffix == ".parquet":
            found.add(p.parent)
        elif p.is_dir():
            folders = {q.parent for q in p.rglob(f"{PARQUET_PREFIX}*.parquet") if q.is_file()}
            if not folders:
                raise InputError(str(p), "", f"no AV2 scenario folder ({PARQUET_PREFIX}*.parquet) found")
            found |= folders
        elif p.exists():
            raise InputError(str(p), "", f"not an AV2 scenario folder or {PARQUET_PREFIX}*.parquet file")
        else:
            raise InputError(str(p), "", "no such file or directory")
    return sorted(found)


def read_file(path: str | os.PathLike[str]) -> Iterator[Scene]:
    """Yield the one scene of a scenario folder (or of the folder of a ``scenario_*.parquet`` path).

    Scored tracks left out of the targets for lacking a valid current state are logged as a warning.
    """
    p = Path(path)
    folder = p.parent if p.is_file() else p
    conversion = convert_scenario(folder)
    if conversion.excluded_scored:
        log.warning(
            "%s: %d scored track(s) not made targets (no valid state at current_index %d): %s",
            folder,
            len(conversion.excluded_scored),
            conversion.scene.current_index,
            ", ".join(conversion.excluded_scored),
        )
    check_scene_values(conversion.scene, str(scenario_files(folder)[0]))  # parquet: track values
    yield conversion.scene
