"""densetnt-rt predict reads dataset files directly: a Waymo TFRecord (every scenario in it) and Argoverse 2
scenario folders, with the same scenes as the readers give (skipped without ../shared/data)."""

from __future__ import annotations

import json

from click.testing import CliRunner

from densetnt_rt.cli import main
from densetnt_rt.readers import av2, waymo
from densetnt_rt.readers.inputs import find_inputs, kind


def test_inputs_of_every_kind_are_found(shared_data, tmp_path):
    found = find_inputs([shared_data / "waymo", shared_data / "av2", shared_data / "av2_sensor"])
    kinds = [kind(p) for p in found]
    assert kinds.count("waymo") == len(list((shared_data / "waymo").glob("*.tfrecord*")))
    assert kinds.count("av2") == len(av2.find_inputs([shared_data / "av2", shared_data / "av2_sensor"]))
    (tmp_path / "notes.txt").write_text("x")
    assert find_inputs([tmp_path]) == []  # nothing predictable in a folder of other files


def test_predict_on_a_tfrecord_and_av2_folders(shared_data, tmp_path):
    tf = sorted((shared_data / "waymo").glob("*.tfrecord*"))[0]
    folders = av2.find_inputs([shared_data / "av2"])[:1]
    out = tmp_path / "p.jsonl"
    res = CliRunner().invoke(main, ["predict", str(tf), *map(str, folders), "-o", str(out)])
    assert res.exit_code == 0, res.output
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    want = [s for s in waymo.read_file(tf)] + [s for f in folders for s in av2.read_file(f)]
    assert [l["scenario_id"] for l in lines] == [s.scenario_id for s in want]
    for line, scene in zip(lines, want):
        assert [p["track_id"] for p in line["predictions"]] == list(scene.targets)
    assert f"in {len(want)} scenes" in res.output and "0 inputs failed" in res.output


def test_a_bad_tfrecord_is_one_line_and_the_others_still_predict(shared_data, tmp_path):
    bad = tmp_path / "broken.tfrecord"
    bad.write_bytes(bytes(40))
    good = sorted((shared_data / "waymo").glob("*.tfrecord*"))[0]
    out = tmp_path / "p.jsonl"
    res = CliRunner().invoke(main, ["predict", str(bad), str(good), "-o", str(out)])
    assert res.exit_code == 1
    errors = [l for l in res.output.splitlines() if l.startswith("error: ")]
    assert len(errors) == 1 and "broken.tfrecord: record 0" in errors[0]
    assert len(out.read_text().splitlines()) == len(list(waymo.read_file(good)))
