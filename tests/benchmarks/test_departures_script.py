"""benchmarks/departures.py: each variant switches exactly its departure off in every bundle, and one run on the
first real scene of each set (skipped without ../shared/data)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture()
def departures(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    for name in ("departures", "accuracy"):
        sys.modules.pop(name, None)
    import departures

    return departures


def test_variants_switch_one_departure_off_in_every_bundle(departures) -> None:
    shipped = departures.variant(None, {})
    for spec in shipped.models.values():  # the shipped pack has every departure on
        assert spec.goals.envelope_horizon_s > 0 and spec.vectoriser.submap_horizon_s > 0
        assert spec.decode.smooth_degree > 0
    off = departures.variant(None, departures.VARIANTS["map goals only (paper)"])
    for agent, spec in off.models.items():
        assert spec.goals.envelope_horizon_s == 0.0
        assert spec.vectoriser == shipped.models[agent].vectoriser and spec.decode == shipped.models[agent].decode
    smooth = departures.variant(None, departures.VARIANTS["completer output (no smoothing)"])
    assert all(s.decode.smooth_degree == 0 for s in smooth.models.values())


def test_one_scene_per_real_set(departures, shared_data, tmp_path) -> None:
    departures.main(["--max-scenes", "1", "--out", str(tmp_path)])
    result = json.loads((tmp_path / "departures.json").read_text())
    assert set(result["sets"]) == {"waymo", "waymo_gd_report", "av2"}
    for rows in result["sets"].values():
        assert list(rows) == list(departures.VARIANTS)
        assert all(r["n"] > 0 and 0.0 <= r["MR@3s"] <= 1.0 for r in rows.values())
    assert (tmp_path / "departures.md").read_text().startswith("## Departures")
