"""`densetnt-rt predict` with an exported bundle: output format, bad scenes skipped with one line, no partial
output, future states never read, deterministic output."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
from click.testing import CliRunner

from densetnt_rt.cli import main
from densetnt_rt.predictor import Predictor
from densetnt_rt.scene import save_scene
from densetnt_rt.scene.resample import resample_observed
from tests.scenes import straight_road_scene


def _scenes(tmp_path):
    d = tmp_path / "scenes"
    save_scene(replace(straight_road_scene(), scenario_id="a", targets=("1", "2")), d / "a.json")
    save_scene(replace(straight_road_scene(heading_rad=1.0), scenario_id="b"), d / "b.json.gz")
    return d


def test_predict_writes_one_line_per_scenario(bundle, tmp_path):
    out = tmp_path / "p.jsonl"
    res = CliRunner().invoke(
        main, ["predict", str(_scenes(tmp_path)), "--model", str(bundle), "-o", str(out), "--k", "4"]
    )
    assert res.exit_code == 0, res.output
    lines = [json.loads(l) for l in out.read_text().splitlines()]
    assert [l["scenario_id"] for l in lines] == ["a", "b"]
    pred = lines[0]["predictions"][0]
    assert lines[0]["format"] == "densetnt.predictions/1" and pred["track_id"] == "1"
    assert len(pred["modes"]) == 4 and abs(sum(m["probability"] for m in pred["modes"]) - 1.0) < 1e-5
    assert np.array(pred["modes"][0]["trajectory"]).shape == (80, 2)
    assert "predicted 3 targets in 2 scenes" in res.output


def test_bad_scenes_are_reported_and_skipped_and_nothing_partial_is_left(bundle, tmp_path):
    d = _scenes(tmp_path)
    (d / "c_broken.json").write_text('{"format": "densetnt.scene/1"')
    out = tmp_path / "p.jsonl"
    res = CliRunner().invoke(main, ["predict", str(d), "--model", str(bundle), "-o", str(out)])
    assert res.exit_code == 1
    errors = [l for l in res.output.splitlines() if l.startswith("error: ")]
    assert len(errors) == 1 and "c_broken.json: invalid JSON" in errors[0]
    assert len(out.read_text().splitlines()) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.jsonl", "scenes"]  # no temporary file


def test_a_bad_bundle_is_one_line_and_writes_no_output(tmp_path):
    bad = tmp_path / "bundle"
    bad.mkdir()
    (bad / "model.json").write_text('{"schema": "densetnt.bundle/99"}')
    out = tmp_path / "p.jsonl"
    res = CliRunner().invoke(main, ["predict", str(_scenes(tmp_path)), "--model", str(bad), "-o", str(out)])
    assert res.exit_code == 1 and "unknown bundle schema 'densetnt.bundle/99'" in res.output
    assert not out.exists()


def test_future_states_never_change_a_prediction_and_output_is_deterministic(bundle):
    predictor = Predictor.load(bundle)
    scene = replace(straight_road_scene(), targets=("1", "2"))
    full, stripped, again = predictor.predict(scene), predictor.predict(scene.observed()), predictor.predict(scene)
    for a, b, c in zip(full, stripped, again):
        np.testing.assert_array_equal(a.trajectories, b.trajectories)
        np.testing.assert_array_equal(a.probabilities, b.probabilities)
        np.testing.assert_array_equal(a.trajectories, c.trajectories)


def test_other_rates_are_resampled_to_the_models_step_and_said(bundle, tmp_path):
    scene = replace(straight_road_scene(), dt_s=0.2)
    save_scene(scene, tmp_path / "slow.json")
    out = tmp_path / "p.jsonl"
    res = CliRunner().invoke(main, ["predict", str(tmp_path / "slow.json"), "--model", str(bundle), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "1 scenes at another rate resampled to the model's step" in res.output
    record = json.loads(out.read_text())
    assert record["model"]["vehicle"]["dt_s"] == 0.1
    want = Predictor.load(bundle).predict(resample_observed(scene.observed(), 0.1))
    got = [np.array(m["trajectory"]) for m in record["predictions"][0]["modes"]]
    np.testing.assert_allclose(got[0], want[0].trajectories[0], atol=1e-3)


def test_recorded_timestamp_jitter_is_predicted_at_the_models_rate_and_said(bundle, tmp_path):
    scene = replace(straight_road_scene(), dt_s=0.0995)  # a Waymo scenario's mean recorded step
    save_scene(scene, tmp_path / "jitter.json")
    out = tmp_path / "p.jsonl"
    res = CliRunner().invoke(main, ["predict", str(tmp_path / "jitter.json"), "--model", str(bundle), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "1 scenes with a mean step within 2% of the model's (predicted at it)" in res.output
    exact = Predictor.load(bundle).predict(replace(scene, dt_s=0.1))[0]
    line = json.loads(out.read_text())["predictions"][0]
    np.testing.assert_allclose(np.array(line["modes"][0]["trajectory"]), exact.trajectories[0], atol=1e-3)
    far = replace(scene, dt_s=0.097)  # 3 % off: resampled, not predicted as if at 0.1 s
    save_scene(far, tmp_path / "far.json")
    res = CliRunner().invoke(main, ["predict", str(tmp_path / "far.json"), "--model", str(bundle), "-o", str(out)])
    assert res.exit_code == 0 and "1 scenes at another rate resampled" in res.output and "within 2%" not in res.output


def test_dash_writes_json_lines_to_stdout_with_provenance(bundle, tmp_path):
    res = CliRunner().invoke(main, ["predict", str(_scenes(tmp_path)), "--model", str(bundle), "-o", "-"])
    assert res.exit_code == 0, res.stderr
    lines = [json.loads(l) for l in res.stdout.splitlines()]
    assert [l["scenario_id"] for l in lines] == ["a", "b"]  # stdout holds only the JSON lines
    assert "predicted 3 targets in 2 scenes" in res.stderr
    doc = json.loads((bundle / "model.json").read_text())
    info = lines[0]["model"]["vehicle"]
    assert info["model_id"] == doc["model_id"] and info["weights_sha256"] == doc["weights"]["sha256"]
    assert (
        info["exported_by"] == doc["producer"]["densetnt"] and info["runtime"] and info["horizons_s"] == [3.0, 5.0, 8.0]
    )
    assert set(lines[0]["predictions"][0]["goals"][0]) == {"probability", "3s", "5s", "8s"}


def test_thread_counts_agree_within_the_export_tolerance(bundle):
    scene = replace(straight_road_scene(), targets=("1", "2"))
    one, two = Predictor.load(bundle, threads=1).predict(scene), Predictor.load(bundle, threads=2).predict(scene)
    for a, b in zip(one, two):
        np.testing.assert_allclose(a.trajectories, b.trajectories, atol=1e-3)
        np.testing.assert_allclose(a.probabilities, b.probabilities, atol=1e-4)


def test_worker_processes_write_the_same_lines_in_input_order(bundle, tmp_path):
    d = _scenes(tmp_path)
    (d / "c_broken.json").write_text('{"format": "densetnt.scene/1"')
    outs = []
    for workers in ("1", "2"):
        out = tmp_path / f"p{workers}.jsonl"
        res = CliRunner().invoke(
            main, ["predict", str(d), "--model", str(bundle), "-o", str(out), "--workers", workers, "--threads", "1"]
        )
        assert res.exit_code == 1 and "c_broken.json" in res.output, res.output
        assert f"{workers} worker" in res.output
        outs.append(out.read_text())
    assert outs[0] == outs[1] and [json.loads(l)["scenario_id"] for l in outs[0].splitlines()] == ["a", "b"]


def test_an_unavailable_execution_provider_is_one_line_and_writes_no_output(bundle, tmp_path):
    out = tmp_path / "p.jsonl"
    res = CliRunner().invoke(
        main, ["predict", str(_scenes(tmp_path)), "--model", str(bundle), "-o", str(out), "--provider", "tensorrt"]
    )
    assert res.exit_code == 1
    assert "execution provider 'tensorrt' is not available in this onnxruntime build (available: cpu" in res.output
    assert not out.exists()
    ok = CliRunner().invoke(
        main,
        [
            "predict",
            str(_scenes(tmp_path)),
            "--model",
            str(bundle),
            "-o",
            str(out),
            "--provider",
            "CPUExecutionProvider",
        ],
    )
    assert ok.exit_code == 0, ok.output
