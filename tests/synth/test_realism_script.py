"""benchmarks/realism.py runs end to end on a few synthetic scenes (real data optional) and writes its outputs."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def _load():
    spec = importlib.util.spec_from_file_location("realism", ROOT / "benchmarks" / "realism.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_realism_writes_table_and_histograms(tmp_path, capsys):
    realism = _load()
    assert realism.main(["-n", "3", "--data", str(tmp_path / "no-data"), "--out", str(tmp_path / "out")]) == 0
    text = (tmp_path / "out" / "realism.md").read_text()
    assert "| speed_mps | vehicle |" in text and "lane_offset_m" in text
    assert (tmp_path / "out" / "realism.png").stat().st_size > 10_000
    assert "scenes/s" in capsys.readouterr().out


def test_statistics_of_a_hand_made_scene():
    realism = _load()
    from tests.scenes import straight_road_scene

    stats = realism.collect([straight_road_scene()])
    speed = np.array(stats[("speed_mps", "vehicle")])
    assert np.allclose(speed[speed > 7], 10.0) and np.allclose(speed[speed < 7], 5.0)
    assert np.allclose(stats[("accel_mps2", "vehicle")], 0.0)
    assert np.allclose(stats[("lane_offset_m", "vehicle")], 0.0, atol=1e-9)
    assert stats[("turn_share_8s", "vehicle")] == [0.0, 0.0]
