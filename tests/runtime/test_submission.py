"""Challenge submissions round-trip: the Waymo file is decoded with protobuf from a schema written here from
motion_submission.proto (not the writer's field table), the Argoverse 2 parquet with pyarrow, and both are compared
with the predictions; bad predictions get one line naming the file and no file is written."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

from densetnt_rt.cli import main

_F = descriptor_pb2.FieldDescriptorProto


def _submission_class():
    """MotionChallengeSubmission and the messages it holds, declared from the published proto (proto2)."""
    fp = descriptor_pb2.FileDescriptorProto(name="test_motion_submission.proto", package="t", syntax="proto2")

    def message(name, *fields):
        m = fp.message_type.add(name=name)
        for fname, number, ftype, label, type_name in fields:
            f = m.field.add(name=fname, number=number, type=ftype, label=label)
            if type_name:
                f.type_name = f".t.{type_name}"
            if ftype == _F.TYPE_FLOAT and label == _F.LABEL_REPEATED:
                f.options.packed = True

    opt, rep = _F.LABEL_OPTIONAL, _F.LABEL_REPEATED
    message("Trajectory", ("center_x", 2, _F.TYPE_FLOAT, rep, None), ("center_y", 3, _F.TYPE_FLOAT, rep, None))
    message(
        "ScoredTrajectory",
        ("trajectory", 1, _F.TYPE_MESSAGE, opt, "Trajectory"),
        ("confidence", 2, _F.TYPE_FLOAT, opt, None),
    )
    message(
        "SingleObjectPrediction",
        ("object_id", 1, _F.TYPE_INT32, opt, None),
        ("trajectories", 2, _F.TYPE_MESSAGE, rep, "ScoredTrajectory"),
    )
    message("PredictionSet", ("predictions", 1, _F.TYPE_MESSAGE, rep, "SingleObjectPrediction"))
    message(
        "ChallengeScenarioPredictions",
        ("scenario_id", 1, _F.TYPE_STRING, opt, None),
        ("single_predictions", 2, _F.TYPE_MESSAGE, opt, "PredictionSet"),
    )
    message(
        "MotionChallengeSubmission",
        ("scenario_predictions", 1, _F.TYPE_MESSAGE, rep, "ChallengeScenarioPredictions"),
        ("submission_type", 2, _F.TYPE_INT32, opt, None),
        ("account_name", 3, _F.TYPE_STRING, opt, None),
        ("unique_method_name", 4, _F.TYPE_STRING, opt, None),
        ("authors", 5, _F.TYPE_STRING, rep, None),
        ("affiliation", 6, _F.TYPE_STRING, opt, None),
        ("description", 7, _F.TYPE_STRING, opt, None),
        ("method_link", 8, _F.TYPE_STRING, opt, None),
        ("uses_lidar_data", 9, _F.TYPE_BOOL, opt, None),
        ("uses_camera_data", 10, _F.TYPE_BOOL, opt, None),
        ("uses_public_model_pretraining", 11, _F.TYPE_BOOL, opt, None),
        ("num_model_parameters", 12, _F.TYPE_STRING, opt, None),
    )
    pool = descriptor_pool.DescriptorPool()
    pool.Add(fp)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName("t.MotionChallengeSubmission"))


def _line(sid: str, targets: dict[str, int], k: int = 6, steps: int = 80, seed: int = 0) -> tuple[str, dict]:
    rng = np.random.default_rng(seed)
    preds, truth = [], {}
    for tid in targets:
        traj = rng.normal(0, 30, (k, steps, 2)).round(3)
        prob = rng.dirichlet(np.ones(k)).round(6)
        truth[tid] = (prob, traj)
        preds.append(
            {
                "track_id": tid,
                "agent_type": "vehicle",
                "model": "vehicle",
                "fallback_goals": False,
                "modes": [{"probability": float(p), "trajectory": t.tolist()} for p, t in zip(prob, traj)],
            }
        )
    doc = {
        "format": "densetnt.predictions/1",
        "scenario_id": sid,
        "model": {"vehicle": {"model_id": "m1", "parameters": 218659}},
        "predictions": preds,
    }
    return json.dumps(doc), truth


def _file(tmp_path, *lines: str):
    p = tmp_path / "predictions.jsonl"
    p.write_text("\n".join(lines) + "\n")
    return p


def test_waymo_submission_decodes_to_the_2_hz_points_of_the_predictions(tmp_path):
    a, ta = _line("scen-a", {"17": 0, "4": 1}, seed=1)
    b, tb = _line("scen-b", {"250": 0}, k=3, seed=2)
    out = tmp_path / "sub.binproto"
    res = CliRunner().invoke(
        main,
        [
            "submission",
            "--format",
            "waymo",
            str(_file(tmp_path, a, b)),
            "-o",
            str(out),
            "--account-name",
            "me@example.com",
            "--authors",
            "A. One, B. Two",
        ],
    )
    assert res.exit_code == 0, res.output
    sub = _submission_class().FromString(out.read_bytes())
    assert sub.submission_type == 1 and sub.account_name == "me@example.com"
    assert list(sub.authors) == ["A. One", "B. Two"] and sub.unique_method_name == "densetnt"
    assert sub.num_model_parameters == "219K" and not sub.uses_lidar_data and not sub.uses_camera_data
    assert sub.HasField("uses_public_model_pretraining")
    assert [s.scenario_id for s in sub.scenario_predictions] == ["scen-a", "scen-b"]
    for scen, truth in zip(sub.scenario_predictions, (ta, tb)):
        objects = scen.single_predictions.predictions
        assert [str(o.object_id) for o in objects] == list(truth)
        for o in objects:
            prob, traj = truth[str(o.object_id)]
            assert len(o.trajectories) == len(prob)
            for st, p, t in zip(o.trajectories, prob, traj):
                assert st.confidence == pytest.approx(p, rel=1e-6)
                want = t[4::5]  # future steps 5, 10, ..., 80 (scenario steps 15 ... 90)
                np.testing.assert_allclose(st.trajectory.center_x, want[:, 0], rtol=1e-6, atol=1e-4)
                np.testing.assert_allclose(st.trajectory.center_y, want[:, 1], rtol=1e-6, atol=1e-4)
                assert len(st.trajectory.center_x) == 16


def test_av2_parquet_holds_one_row_per_mode_with_60_points(tmp_path):
    a, ta = _line("av-1", {"focal": 0, "other": 1}, steps=80, seed=3)
    out = tmp_path / "sub.parquet"
    res = CliRunner().invoke(main, ["submission", "--format", "av2", str(_file(tmp_path, a)), "-o", str(out)])
    assert res.exit_code == 0, res.output
    table = pq.read_table(out)
    assert table.column_names == [
        "scenario_id",
        "track_id",
        "probability",
        "predicted_trajectory_x",
        "predicted_trajectory_y",
    ]
    rows = table.to_pylist()
    assert len(rows) == 12 and {r["scenario_id"] for r in rows} == {"av-1"}
    for tid, (prob, traj) in ta.items():
        mine = [r for r in rows if r["track_id"] == tid]
        np.testing.assert_allclose([r["probability"] for r in mine], prob)
        np.testing.assert_allclose(np.array([r["predicted_trajectory_x"] for r in mine]), traj[:, :60, 0])
        np.testing.assert_allclose(np.array([r["predicted_trajectory_y"] for r in mine]), traj[:, :60, 1])


@pytest.mark.parametrize(
    "fmt, line, message",
    [
        ("waymo", _line("s", {"1": 0}, k=7)[0], "scenario s track 1: 7 modes; the challenge takes at most 6"),
        ("waymo", _line("s", {"1": 0}, steps=60)[0], "scenario s track 1: 60 future steps; the challenge needs 80"),
        ("waymo", _line("s", {"car": 0})[0], "scenario s track car: a Waymo object id must be an integer"),
        ("av2", _line("s", {"1": 0}, steps=50)[0], "scenario s track 1: 50 future steps; Argoverse 2 needs 60"),
        ("av2", _line("s", {"1": 0}, k=8)[0], "scenario s track 1: 8 modes; Argoverse 2 takes at most 6"),
        (
            "av2",
            '{"format": "densetnt.predictions/1", "scenario_id": "s", "predictions": [{"modes": []}]}',
            "line 1: predictions[0].track_id: missing track id",
        ),
        ("waymo", "{not json", "line 1: invalid JSON"),
    ],
)
def test_bad_predictions_are_one_line_and_no_file(tmp_path, fmt, line, message):
    out = tmp_path / "sub.out"
    res = CliRunner().invoke(main, ["submission", "--format", fmt, str(_file(tmp_path, line)), "-o", str(out)])
    assert res.exit_code == 1 and message in res.output, res.output
    assert len(res.output.strip().splitlines()) == 1 and not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["predictions.jsonl"]


def test_predictions_of_the_shipped_pack_become_a_submission(tmp_path):
    from pathlib import Path

    import densetnt_rt

    example = sorted((Path(densetnt_rt.__file__).parent / "examples").glob("*.json.gz"))[0]
    preds = tmp_path / "p.jsonl"
    assert CliRunner().invoke(main, ["predict", str(example), "-o", str(preds)]).exit_code == 0
    out = tmp_path / "sub.binproto"
    res = CliRunner().invoke(main, ["submission", "--format", "waymo", str(preds), "-o", str(out)])
    assert res.exit_code == 0, res.output
    sub = _submission_class().FromString(out.read_bytes())
    doc = json.loads(preds.read_text())
    (scen,) = sub.scenario_predictions
    assert scen.scenario_id == doc["scenario_id"]
    assert [str(o.object_id) for o in scen.single_predictions.predictions] == [
        p["track_id"] for p in doc["predictions"]
    ]
    first = doc["predictions"][0]["modes"][0]
    np.testing.assert_allclose(
        scen.single_predictions.predictions[0].trajectories[0].trajectory.center_x,
        np.array(first["trajectory"])[4::5, 0],
        rtol=1e-6,
    )
