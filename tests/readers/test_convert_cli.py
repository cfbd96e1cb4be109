"""`densetnt convert` end to end: every real file converts to valid scene files; a bad input is reported, the
others still convert, the exit code says so, and nothing partial is left behind."""

from __future__ import annotations

import shutil

from click.testing import CliRunner

from densetnt.cli import main
from densetnt_rt.scene import load_scene


def test_converts_every_real_waymo_file(shared_data, tmp_path):
    res = CliRunner().invoke(main, ["convert", "--from", "waymo", str(shared_data / "waymo"), "-o", str(tmp_path)])
    assert res.exit_code == 0, res.output
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["637f20cafde22ff8.json.gz", "eb4b91b10ca94ff2_w0.json.gz", "eb4b91b10ca94ff2_w1.json.gz"]
    counts = [(len(s.tracks), len(s.targets)) for s in (load_scene(tmp_path / f) for f in files)]
    assert counts == [(83, 3), (37, 4), (31, 8)]
    assert "converted 3 scenes (151 tracks, 15 targets) from 3 inputs" in res.output


def test_converts_every_real_av2_folder_with_two_workers(shared_data, tmp_path):
    args = [
        "convert",
        "--from",
        "av2",
        str(shared_data / "av2"),
        str(shared_data / "av2_sensor"),
        "-o",
        str(tmp_path),
        "--workers",
        "2",
        "--no-gzip",
    ]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    scenes = [load_scene(p) for p in sorted(tmp_path.glob("*.json"))]
    assert len(scenes) == 12
    assert sum(len(s.tracks) for s in scenes) == 58 + 11 * 107
    assert sum(len(s.targets) for s in scenes) == 2 + 11 * 39


def test_a_bad_file_is_reported_and_the_others_still_convert(shared_data, tmp_path):
    inputs = tmp_path / "in"
    inputs.mkdir()
    good = shared_data / "waymo" / "637f20cafde22ff8.tfrecord"
    shutil.copy(good, inputs / "a_good.tfrecord")
    raw = bytearray(good.read_bytes())
    raw[5000] ^= 0x10
    (inputs / "b_flipped.tfrecord").write_bytes(bytes(raw))
    (inputs / "c_truncated.tfrecord").write_bytes(good.read_bytes()[:100_000])
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["convert", "--from", "waymo", str(inputs), "-o", str(out)])
    assert res.exit_code == 1
    errors = [l for l in res.output.splitlines() if l.startswith("error: ")]
    assert len(errors) == 2
    assert "b_flipped.tfrecord: record 0:" in errors[0] and "CRC" in errors[0]
    assert "c_truncated.tfrecord: record 0: truncated" in errors[1]
    assert sorted(p.name for p in out.iterdir()) == ["637f20cafde22ff8.json.gz"]  # no partial or temp file
    assert "2 inputs failed" in res.output


def test_a_missing_map_is_reported(shared_data, tmp_path):
    folder = tmp_path / "scn"
    shutil.copytree(shared_data / "av2" / "0a1e6f0a-1817-4a98-b02e-db8c9327d151", folder)
    for f in folder.glob("log_map_archive_*.json"):
        f.unlink()
    res = CliRunner().invoke(main, ["convert", "--from", "av2", str(folder), "-o", str(tmp_path / "out")])
    assert res.exit_code == 1
    assert "map file not found" in res.output
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
