"""densetnt eval scores each scene by its own benchmark: Argoverse 2 metrics on Argoverse scenes, Waymo metrics
with minADE over the challenge's 2 Hz points on the others."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from densetnt.cli import main
from densetnt_rt.evaluation import ade_stride, evaluate_av2
from densetnt_rt.predictor import Predictor
from densetnt_rt.readers import av2
from densetnt_rt.scene import save_scene


def test_minade_uses_the_2_hz_points_at_10_hz():
    assert ade_stride(0.1) == 5 and ade_stride(0.5) == 1 and ade_stride(0.25) == 2
    assert ade_stride(0.3) == 1  # no whole number of steps per 0.5 s: every step


def test_eval_reports_argoverse_metrics_on_argoverse_scenes(shared_data, tmp_path):
    folders = av2.find_inputs([shared_data / "av2", shared_data / "av2_sensor"])[:3]
    scenes = [s for f in folders for s in av2.read_file(f)]
    for s in scenes:
        save_scene(s, tmp_path / "scenes" / f"{s.scenario_id}.json.gz")
    out = tmp_path / "m.json"
    res = CliRunner().invoke(
        main, ["eval", "runtime/densetnt_rt/models/default", "--data", str(tmp_path / "scenes"), "-o", str(out)]
    )
    assert res.exit_code == 0, res.output
    assert "Argoverse 2 (focal tracks with a full 6 s future, K = 6): 3 of 3 scenes" in res.output
    assert "minADE@3s" not in res.output  # no Waymo table for an all-Argoverse set
    report = json.loads(out.read_text())["argoverse2"]
    # the same figures from the runtime's Argoverse metrics on the focal tracks of the scenes read directly
    row, n = evaluate_av2(Predictor.load(), scenes)
    assert n == report["focal_tracks"] == 3
    for key in ("minADE", "minFDE", "MR@2m", "brier-minFDE"):
        assert report[key] == pytest.approx(row[key], rel=1e-3, abs=1e-3)  # the saved scenes round to 1 mm
