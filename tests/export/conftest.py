"""A tiny random-weight model (hidden 16) exported once per session, and the real scenes it is checked on."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from densetnt.model import DenseTNT, ModelConfig
from densetnt_export.bundle import ExportResult, export_bundle
from densetnt_export.config import BundleConfig
from densetnt_rt.scene import Scene
from tests.conftest import SHARED_DATA
from tests.scenes import straight_road_scene

WAYMO_FILE = SHARED_DATA / "waymo" / "637f20cafde22ff8.tfrecord"
AV2_DIR = SHARED_DATA / "av2" / "0a1e6f0a-1817-4a98-b02e-db8c9327d151"


def tiny_model(seed: int = 0) -> DenseTNT:
    torch.manual_seed(seed)
    return DenseTNT(ModelConfig(hidden_size=16)).eval()


def real_scene(kind: str) -> Scene | None:
    """The recorded Waymo or AV2 fixture scene, or None when ../shared/data is absent."""
    if kind == "waymo" and WAYMO_FILE.is_file():
        from densetnt_rt.readers.waymo import read_file

        return next(iter(read_file(WAYMO_FILE)))
    if kind == "av2" and AV2_DIR.is_dir():
        from densetnt_rt.readers.av2 import read_file

        return next(iter(read_file(AV2_DIR)))
    return None


def hand_scenes() -> list[tuple[str, Scene]]:
    return [
        ("straight", straight_road_scene()),
        ("straight_rotated", straight_road_scene(heading_rad=2.3, offset=(4000.0, -1500.0))),
    ]


@pytest.fixture(scope="session")
def model() -> DenseTNT:
    return tiny_model()


@pytest.fixture(scope="session")
def scenes() -> list[tuple[str, Scene]]:
    """(name, scene) pairs: the hand scenes, plus the recorded ones when present."""
    real = [(k, s) for k in ("waymo", "av2") if (s := real_scene(k)) is not None]
    return hand_scenes() + real


@pytest.fixture(scope="session")
def exported(model: DenseTNT, scenes, tmp_path_factory) -> ExportResult:
    """The float32 bundle of the tiny model, parity-checked on ``scenes`` at export time."""
    out = tmp_path_factory.mktemp("bundles") / "vehicle"
    return export_bundle(model, BundleConfig(), out, scenes=scenes)


@pytest.fixture(scope="session")
def bundle(exported: ExportResult) -> Path:
    return exported.path
