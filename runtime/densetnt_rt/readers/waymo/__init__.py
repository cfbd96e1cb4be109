"""Waymo Open Motion Dataset reader: TFRecord files of ``Scenario`` protos -> scenes (no TensorFlow).

Each record becomes one :class:`~densetnt_rt.scene.model.Scene` with ``source="waymo"`` (see
:mod:`densetnt_rt.readers.waymo.scenario` for the mapping and what is left out). Every problem with a file is an
:class:`~densetnt_rt.errors.InputError` naming the file and the record.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from pathlib import Path

from densetnt_rt.errors import InputError
from densetnt_rt.readers.inputs import TFRECORD_MARK
from densetnt_rt.readers.waymo.dropped import Dropped
from densetnt_rt.readers.waymo.proto import parse_scenario
from densetnt_rt.readers.waymo.scenario import scenario_to_scene
from densetnt_rt.readers.waymo.tfrecord import count_records, iter_records
from densetnt_rt.scene.check import check_scene_values
from densetnt_rt.scene.model import Scene

__all__ = ["Dropped", "count_records", "find_inputs", "read_file", "scenario_to_scene"]


def find_inputs(paths: Iterable[str | os.PathLike[str]]) -> list[Path]:
    """Files as given; each directory becomes its files whose name contains ``.tfrecord``, sorted by name.

    A path that does not exist, or a directory without such files, is an InputError.
    """
    out: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(c for c in p.iterdir() if TFRECORD_MARK in c.name and c.is_file())
            if not found:
                raise InputError(str(p), "", f"no file whose name contains {TFRECORD_MARK!r} in this directory")
            out.extend(found)
        elif p.exists():
            out.append(p)
        else:
            raise InputError(str(p), "", "no such file or directory")
    return out


def read_file(
    path: str | os.PathLike[str], dropped: Dropped | None = None, start: int = 0, stop: int | None = None
) -> Iterator[Scene]:
    """Yield one scene per record of the TFRecord file at ``path`` (only records ``start <= index < stop``).

    A bad record raises InputError after the scenes of the records before it were yielded. When ``dropped``
    is given, the counts of what conversion left out are added to it (print ``dropped.describe()``).
    """
    name = str(path)
    for index, data in enumerate(iter_records(path, start, stop), start):
        scene, left_out = scenario_to_scene(parse_scenario(data, name, index), name, index)
        check_scene_values(scene, name, f"record {index}")
        if dropped is not None:
            dropped.add(left_out)
        yield scene
