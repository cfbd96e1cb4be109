"""Scene files: round trip, gzip, the JSON Schema, and one-line errors that name the file and the field."""

from __future__ import annotations

import copy
import gzip
import json
from importlib import resources

import numpy as np
import pytest

from densetnt_rt.errors import InputError
from densetnt_rt.scene import load_scene, save_scene, scene_from_dict, scene_to_dict
from tests.scenes import straight_road_scene


def _doc():
    return scene_to_dict(straight_road_scene())


def test_round_trip_plain_and_gzip(tmp_path):
    scene = straight_road_scene()
    for name in ("s.json", "s.json.gz"):
        save_scene(scene, tmp_path / name)
        back = load_scene(tmp_path / name)
        assert back.scenario_id == scene.scenario_id and back.targets == scene.targets
        np.testing.assert_allclose(back.tracks[0].states, scene.tracks[0].states, atol=1e-6)
        np.testing.assert_allclose(back.map.lanes[0].centerline, scene.map.lanes[0].centerline)
    assert (tmp_path / "s.json.gz").read_bytes()[:2] == b"\x1f\x8b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json", "s.json.gz"]  # no temp files left


def test_the_schema_accepts_what_we_write():
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(resources.files("densetnt_rt").joinpath("schema/scene.schema.json").read_text())
    jsonschema.validate(_doc(), schema)
    bad = _doc()
    bad["tracks"][0]["type"] = "tram"
    with pytest.raises(jsonschema.ValidationError, match="tram"):
        jsonschema.validate(bad, schema)


def _error(doc, name="scene.json") -> str:
    with pytest.raises(InputError) as e:
        scene_from_dict(doc, name)
    msg = str(e.value)
    assert "\n" not in msg
    return msg


def test_errors_name_the_file_and_the_field():
    d = _doc()
    d["tracks"][1]["states"][7] = d["tracks"][1]["states"][7][:5]
    assert _error(d) == "scene.json: tracks[1].states[7]: expected 6 numbers, got 5"
    d = _doc()
    d["tracks"][0]["states"][3][1] = float("nan")
    assert _error(d) == "scene.json: tracks[0].states[3][1]: expected a finite number, got nan"
    d = _doc()
    d["tracks"][0]["type"] = "tram"
    assert _error(d).startswith("scene.json: tracks[0].type: unknown agent type 'tram'")
    d = _doc()
    d["targets"] = ["nope"]
    assert _error(d) == "scene.json: targets[0]: 'nope' is not the id of a track"
    d = _doc()
    d["tracks"][0]["states"][10][5] = 0.0
    assert _error(d) == "scene.json: targets[0]: track '1' has no valid state at current_index 10"
    d = _doc()
    del d["dt_s"]
    assert _error(d) == "scene.json: dt_s: missing required field"
    d = _doc()
    d["map"]["lanes"][0]["centerline"] = [[0.0, 0.0]]
    assert _error(d) == "scene.json: map.lanes[0].centerline: expected at least 2 points, got 1"
    d = _doc()
    d["tracks"].append(copy.deepcopy(d["tracks"][0]))
    assert _error(d) == "scene.json: tracks[2].id: duplicate track id '1'"
    d = _doc()
    d["format"] = "other/2"
    assert _error(d) == "scene.json: format: expected 'densetnt.scene/1', got 'other/2'"


def test_unreadable_files_give_one_line(tmp_path):
    p = tmp_path / "broken.json"
    p.write_text('{"format": "densetnt.scene/1", ')
    with pytest.raises(InputError, match=r"^.*broken.json: invalid JSON at line 1 column 32"):
        load_scene(p)
    g = tmp_path / "trunc.json.gz"
    g.write_bytes(gzip.compress(json.dumps(_doc()).encode())[:50])
    with pytest.raises(InputError, match="corrupt gzip data"):
        load_scene(g)
    with pytest.raises(InputError, match="cannot read file"):
        load_scene(tmp_path / "missing.json")
    (tmp_path / "list.json").write_text("[1, 2]")
    with pytest.raises(InputError, match=r"list.json: \(document\): expected an object, got a list"):
        load_scene(tmp_path / "list.json")


def test_observed_strips_the_future():
    scene = straight_road_scene()
    obs = scene.observed()
    assert obs.num_steps == 11 and not obs.has_future and scene.has_future
    back = scene_from_dict(scene_to_dict(obs))
    assert back.tracks[0].states.shape == (11, 6)
