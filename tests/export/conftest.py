"""A tiny random-weight model (hidden 16) exported once per session, and the real scenes it is checked on; and the
tiny scene models (polyline frames, the shared goal context on the scene lattice) the shared-context and map
stream tests read, each exported once per session (a scene bundle's eight graphs take a minute or two)."""

from __future__ import annotations

from dataclasses import replace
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


SCENE_CFG = ModelConfig(
    hidden_size=16,
    subgraph_depth=1,
    encoder="scene",
    global_radius_m=50.0,
    goal_radius_m=20.0,
    goal_context="shared",
)


def export_scene_bundle(cfg: ModelConfig, folder: Path) -> Path:
    """A random-weight scene model of ``cfg`` exported on the scene lattice, its zero-started layers drawn at
    random so that they count in the graphs' outputs."""
    torch.manual_seed(0)
    bc = BundleConfig()
    vectoriser = replace(bc.vectoriser, frame="polyline", lane_route=cfg.goal_route == "lane")
    bc = replace(bc, vectoriser=vectoriser, goals=replace(bc.goals, lattice="scene"))
    model = DenseTNT(cfg).eval()
    if model.scorer.target_goal is not None:  # its output starts at zero: make the layer count
        torch.nn.init.normal_(model.scorer.target_goal.out.weight, 0.0, 0.5)
    if model.scorer.route_in is not None:  # the same for the route feature
        torch.nn.init.normal_(model.scorer.route_in.weight, 0.0, 2.0)
    if model.route is not None and model.route.lane is not None:  # and for the lane route features
        torch.nn.init.normal_(model.route.lane.weight, 0.0, 2.0)
    return export_bundle(model, bc, folder / "b").path


@pytest.fixture(scope="session")
def map_context_bundle(tmp_path_factory) -> Path:
    """A ``map_context: map`` scene bundle (map and agent encoders as separate graphs, the map stream's). Its
    goal radius is 12 m: the map stream's first-frame test needs weights whose picks stay put (random heatmaps are
    flat, docs/decisions.md), which these are."""
    cfg = replace(SCENE_CFG, map_context="map", goal_radius_m=12.0)
    return export_scene_bundle(cfg, tmp_path_factory.mktemp("map_context"))


def reuse_graphs(monkeypatch, bundle: Path) -> list:
    """Let ``export_bundle`` take the graphs of ``bundle`` (exported from identical weights) instead of exporting
    them (slow, and tested on its own); returns the list each call's ``workers`` argument is appended to."""
    import onnx

    import densetnt_export.bundle as bundle_module
    from densetnt_export.onnx_export import ExportedGraph

    asked: list = []

    def export_graphs(modules, sigs, opset, exporter, workers, done):
        asked.append(workers)
        out = {n: ExportedGraph(n, onnx.load(str(bundle / f"{n}.onnx")), "dynamo", 0.0) for n in sigs}
        for e in out.values():
            done(e)
        return out

    monkeypatch.setattr(bundle_module, "export_graphs", export_graphs)
    return asked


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
