"""benchmarks/accuracy.py: the bar check on hand rows, the Argoverse target choice on a hand scene, and one run
on the first real scene of each set (skipped without ../shared/data)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture()
def accuracy(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    sys.modules.pop("accuracy", None)
    import accuracy

    return accuracy


def test_bar_needs_every_horizon(accuracy) -> None:
    rows = {
        accuracy.PACK: {"minFDE@3s": 0.5, "MR@3s": 0.1, "minFDE@6s": 3.0, "MR@6s": 0.2},
        accuracy.FAN: {"minFDE@3s": 1.0, "MR@3s": 0.3, "minFDE@6s": 4.0, "MR@6s": 0.2},
    }
    bar = accuracy.bar_check(rows, (3, 6))
    assert bar["minFDE_ratio"] == pytest.approx({"3s": 0.5, "6s": 0.75})
    assert bar["ratio_bar"] is True  # 0.75 itself passes
    assert bar["lower_MR"] is False  # equal at 6 s is not lower


def test_av2_targets_need_a_full_future_and_a_scored_type(accuracy) -> None:
    from densetnt_rt.scene.model import Scene, Track

    def track(tid: str, kind: str, valid_until: int) -> Track:
        states = np.zeros((110, 6))
        states[: valid_until + 1, 5] = 1.0
        return Track(id=tid, type=kind, length_m=4.0, width_m=2.0, states=states)

    tracks = (
        track("full", "vehicle", 109),
        track("short", "vehicle", 108),
        track("ped", "pedestrian", 109),
        track("static", "other", 109),
    )
    scene = Scene(scenario_id="hand", dt_s=0.1, current_index=49, tracks=tracks, targets=("full",))
    assert accuracy.av2_targets(scene) == ("full", "ped")


def test_one_scene_per_real_set(accuracy, shared_data, tmp_path, capsys) -> None:
    accuracy.main(["--synth-scenes", "0", "--max-scenes", "1", "--stream", "2", "--out", str(tmp_path)])
    result = json.loads((tmp_path / "accuracy.json").read_text())
    assert set(result["real"]) == {"waymo", "waymo_gd_report", "av2"}
    for r in result["real"].values():  # the shipped pack has no map stream: streamed equals cold
        assert r["predictors"][accuracy.STREAMED] == r["predictors"][accuracy.PACK]
    av2 = result["real"]["av2"]
    assert av2["horizons_s"] == [3, 6] and av2["focal"][accuracy.PACK]["n"] == 1
    assert av2["predictors"][accuracy.PACK]["n@6s"] > 1  # every full-future track, not only the focal one
    assert 0.0 <= av2["coverage"]["1m@6s"] <= av2["coverage"]["2m@6s"] <= 1.0
    text = (tmp_path / "accuracy.md").read_text()
    assert "pack/fan minFDE: 3s" in text and "| 8s |" in text and "Focal tracks only" in text
    assert "done in" in capsys.readouterr().out


def test_a_track_repeated_by_two_scenes_is_scored_once(accuracy) -> None:
    from dataclasses import replace

    from densetnt_rt.baselines import BaselinePredictor
    from densetnt_rt.scene.model import Scene, Track

    states = np.zeros((110, 6))
    states[:, 0] = np.arange(110) * 0.5  # 5 m/s along x, valid throughout
    states[:, 3] = 5.0
    states[:, 5] = 1.0
    a = Track(id="a", type="vehicle", length_m=4.0, width_m=2.0, states=states)
    b = Track(id="b", type="vehicle", length_m=4.0, width_m=2.0, states=states + [0, 10, 0, 0, 0, 0])
    first = Scene(scenario_id="w0_00", dt_s=0.1, current_index=49, tracks=(a, b), targets=("a",))
    second = replace(first, scenario_id="w0_01", targets=("b",))  # same window, another focal track
    row, scored = accuracy.score_av2(BaselinePredictor("constant_velocity"), [first, second], "hand")
    assert [s.pred.track_id for s in scored] == ["a", "b"] and all(s.focal for s in scored)
    assert row["minFDE@6s"] == pytest.approx(0.0, abs=1e-9)


def _scored(accuracy, scene: str, tid: str, end_x: float, truth_x: float, focal: bool = False):
    """A one-mode prediction ending at (end_x, 0) after 80 steps against a truth ending at (truth_x, 0)."""
    from densetnt_rt.predictor import TargetPrediction

    steps = np.linspace(0.0, 1.0, 80)[:, None]
    traj = (steps * [end_x, 0.0])[None]  # (1, 80, 2)
    pred = TargetPrediction(
        tid, "vehicle", "vehicle", np.ones(1), traj, np.zeros((1, 3, 2)), np.zeros((0, 2)), np.zeros(0), False
    )
    return accuracy.Scored(pred, np.zeros(2), steps * [truth_x, 0.0], np.ones(80, bool), scene=scene, focal=focal)


def test_paired_rows_match_targets_by_scene_and_track(accuracy) -> None:
    pack = [_scored(accuracy, "s0", "a", 12.0, 10.0), _scored(accuracy, "s1", "a", 14.0, 10.0)]
    previous = [_scored(accuracy, "s1", "a", 11.0, 10.0), _scored(accuracy, "s0", "a", 11.0, 10.0)]  # other order
    rows = accuracy.paired_rows(pack, previous, (8,))
    r = rows["minFDE@8s"]
    assert (r["mean_a"], r["mean_b"], r["n"], r["scenes"]) == (pytest.approx(3.0), pytest.approx(1.0), 2, 2)
    assert r["ratio"] == pytest.approx(3.0) and r["low"] == pytest.approx(2.0) and r["high"] == pytest.approx(4.0)
    with pytest.raises(KeyError):
        accuracy.paired_rows(pack, [_scored(accuracy, "s2", "a", 1.0, 1.0)] * 2, (8,))


def test_previous_pack_is_paired_on_every_set(accuracy, shared_data, tmp_path) -> None:
    pack = str(ROOT / "runtime" / "densetnt_rt" / "models" / "default")
    accuracy.main(["--synth-scenes", "1", "--max-scenes", "1", "--previous", pack, "--out", str(tmp_path)])
    result = json.loads((tmp_path / "accuracy.json").read_text())
    assert set(result["paired"]) == {"waymo", "waymo_gd_report", "av2"} | {
        f"synthetic {a}" for a in ("vehicle", "pedestrian", "cyclist")
    }
    for name, by_h in result["paired"].items():
        rows = (
            result["synthetic"][name.split()[1]] if name.startswith("synthetic") else result["real"][name]["predictors"]
        )
        for key, r in by_h.items():  # the same pack twice: ratio 1, and the paired means are the table's
            assert r["mean_a"] == pytest.approx(rows[accuracy.PACK][key], nan_ok=True)
            assert r["ratio"] == r["low"] == r["high"] == 1.0 or r["n"] == 0
    assert "## The pack against the previous pack" in (tmp_path / "accuracy.md").read_text()
