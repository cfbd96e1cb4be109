"""What ``densetnt-rt predict`` and ``summary`` accept: scene files (``*.json``, ``*.json.gz``), Waymo Open Motion
TFRecords (any file whose name contains ``.tfrecord``; several scenarios each) and Argoverse 2 scenario folders
(those holding ``scenario_*.parquet``), given directly or as folders of them.

Waymo files need protobuf (``pip install 'densetnt-rt[waymo]'``), Argoverse 2 folders pyarrow (``[av2]``); a
missing one is a one-line InputError naming the input.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

from densetnt_rt.errors import InputError
from densetnt_rt.scene import Scene

SCENE_SUFFIXES = (".json", ".json.gz")
TFRECORD_MARK = ".tfrecord"
AV2_PREFIX = "scenario_"  # an Argoverse 2 scenario folder holds scenario_<id>.parquet


def kind(path: Path) -> str | None:
    """ "scene", "waymo", "av2" or None (not an input)."""
    if path.is_dir():
        return "av2" if any(path.glob(f"{AV2_PREFIX}*.parquet")) else None
    if path.name.endswith(SCENE_SUFFIXES):
        return "scene"
    if TFRECORD_MARK in path.name:
        return "waymo"
    if path.name.startswith(AV2_PREFIX) and path.suffix == ".parquet":
        return "av2"
    return None


def find_inputs(paths) -> list[Path]:
    """Inputs as given (a file of an unknown kind is kept: reading it gives its error); a folder that is not
    itself an Argoverse 2 scenario becomes its inputs (one level down), sorted."""
    out: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir() and kind(p) is None:
            out += sorted(c for c in p.iterdir() if kind(c) is not None)
        else:
            out.append(p)
    return out


def find_inputs_under(path: str | os.PathLike[str]) -> list[Path]:
    """Every input in the tree under ``path`` (or ``path`` itself if it is a file), sorted: scene files, files
    whose name contains ``.tfrecord`` and Argoverse 2 scenario folders. FileNotFoundError when there is none."""
    p = Path(path)
    if p.is_file():
        return [p]
    if not p.is_dir():
        raise FileNotFoundError(f"{p}: no such file or directory")
    found: list[Path] = []
    for root, _, names in os.walk(p):
        if any(n.startswith(AV2_PREFIX) and n.endswith(".parquet") for n in names):
            found.append(Path(root))
            continue
        found += [Path(root) / n for n in names if TFRECORD_MARK in n or n.endswith(SCENE_SUFFIXES)]
    if not found:
        raise FileNotFoundError(f"{p}: no Waymo TFRecords (*.tfrecord*), Argoverse 2 scenarios or scene files")
    return sorted(found)


def iter_input(path: Path, start: int = 0, stop: int | None = None) -> Iterator[tuple[int, Scene]]:
    """(record index, scene) of one input for records ``start <= index < stop``: a TFRecord's records (the earlier
    ones stepped over by their length headers), else the input's one scene as record 0."""
    if kind(path) == "waymo":
        waymo = _reader("waymo", "google.protobuf", "protobuf", path)
        yield from enumerate(waymo.read_file(path, start=start, stop=stop), start)
    elif start == 0 and (stop is None or stop > 0):
        (scene,) = read_input(path)
        yield 0, scene


def read_input(path: Path) -> list[Scene]:
    """Every scene of one input; InputError naming the input when it is unreadable or of an unknown kind."""
    k = kind(path)
    if k == "scene":
        from densetnt_rt.scene import load_scene

        return [load_scene(path)]
    if k == "waymo":
        waymo = _reader("waymo", "google.protobuf", "protobuf", path)
        return list(waymo.read_file(path))
    if k == "av2":
        av2 = _reader("av2", "pyarrow", "pyarrow", path)
        return list(av2.read_file(path))
    raise InputError(
        str(path),
        "",
        "not a scene file (*.json, *.json.gz), a Waymo TFRecord (*.tfrecord*) or an Argoverse 2 scenario folder",
    )


def _reader(name: str, module: str, package: str, path: Path):
    import importlib
    import importlib.util

    if importlib.util.find_spec(module.split(".")[0]) is None:
        raise InputError(
            str(path),
            "",
            f"reading {'Waymo TFRecords' if name == 'waymo' else 'Argoverse 2 scenarios'} "
            f"needs {package}: pip install 'densetnt-rt[{name}]'",
        )
    return importlib.import_module(f"densetnt_rt.readers.{name}")
