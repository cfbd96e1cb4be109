"""Small synthetic datasets as Waymo TFRecords for the streaming tests."""

from __future__ import annotations

from pathlib import Path

from densetnt.synth import SynthConfig, generate_scene
from densetnt.writers.waymo import write_scenarios


def write_tfrecords(folder: Path, files: int, per_file: int, first_seed: int = 0) -> list[Path]:
    """``files`` TFRecords of ``per_file`` synthetic scenes each (seeds from ``first_seed``), each with a vehicle
    target."""
    folder.mkdir(parents=True, exist_ok=True)
    out, seed = [], first_seed
    for k in range(files):
        scenes = [generate_scene(seed + i, SynthConfig(), target_type="vehicle") for i in range(per_file)]
        seed += per_file
        path = folder / f"t.tfrecord-{k:05d}-of-{files:05d}"
        write_scenarios(path, scenes)
        out.append(path)
    return out
