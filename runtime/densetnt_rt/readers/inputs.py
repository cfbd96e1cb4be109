"""What ``densetnt-rt predict`` and ``summary`` accept: scene files (``*.json``, ``*.json.gz``), Waymo Open Motion
TFRecords (any file whose name contains ``.tfrecord``; several scenarios each) and Argoverse 2 scenario folders
(those holding ``scenario_*.parquet``), given directly or as folders of them.

Waymo files need protobuf (``pip install 'densetnt-rt[waymo]'``), Argoverse 2 folders pyarrow (``[av2]``); a
missing one is a one-line InputError naming the input.
"""

from __future__ import annotations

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
