"""benchmarks/pricing.py: variants parse and override the pack's model section with the right types, a scene
variant gets polyline frames and the scene radii, and an exported variant's manifest says what was asked."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture()
def pricing(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    sys.modules.pop("pricing", None)
    import pricing

    return pricing


def test_variants_parse_and_type_their_overrides(pricing) -> None:
    assert pricing.parse_variant("a:hidden_size=32,subgraph_depth=1") == (
        "a",
        {"hidden_size": "32", "subgraph_depth": "1"},
    )
    assert pricing.parse_variant("pack:") == ("pack", {})
    for bad in ("no-colon", ":hidden_size=3", "a:hidden_size"):
        with pytest.raises(SystemExit, match="expected NAME:KEY=VALUE"):
            pricing.parse_variant(bad)
    base = json.loads(pricing.PACK_MODEL.read_text())["model"]
    raw = pricing.model_section(base, {"hidden_size": "32", "coord_scale": "0.2"})
    assert raw["hidden_size"] == 32 and isinstance(raw["hidden_size"], int) and raw["coord_scale"] == 0.2
    assert raw["subgraph_depth"] == base["subgraph_depth"] and raw["encoder"] == "target"
    scene = pricing.model_section(base, {"encoder": "scene", "goal_radius_m": "12"})
    assert scene["encoder"] == "scene" and scene["global_radius_m"] == 50.0 and scene["goal_radius_m"] == 12.0
    with pytest.raises(SystemExit, match="unknown model key 'hidden'"):
        pricing.model_section(base, {"hidden": "3"})


def test_an_exported_variant_is_what_was_asked(pricing, tmp_path) -> None:
    overrides = {"encoder": "scene", "hidden_size": "8", "subgraph_depth": "1", "goal_context": "shared"}
    path = pricing.export_variant("tiny", {**overrides, "goals.lattice": "scene"}, tmp_path, 0)
    assert path == tmp_path / "tiny"
    manifest = json.loads((path / "model.json").read_text())
    assert manifest["model"]["hidden_size"] == 8 and manifest["model"]["encoder"] == "scene"
    assert manifest["model"]["goal_context"] == "shared" and manifest["goals"]["lattice"] == "scene"
    assert manifest["vectoriser"]["frame"] == "polyline" and "goal_context" in manifest["graphs"]
