"""Synthetic scenes written as Waymo Scenario TFRecords read back as the same scenes (what the format holds), and
``densetnt synth --format waymo`` writes the dataset's shard layout."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from densetnt.cli import main
from densetnt.synth import SynthConfig, generate_scene
from densetnt.writers.waymo import scene_to_scenario, write_scenarios
from densetnt_rt.readers.waymo import count_records, read_file


@pytest.fixture(scope="module")
def round_trip(tmp_path_factory):
    scenes = [generate_scene(seed, SynthConfig()) for seed in (3, 5)]
    path = tmp_path_factory.mktemp("w") / "s.tfrecord"
    assert write_scenarios(path, scenes) == 2
    return scenes, list(read_file(path))


def test_tracks_targets_and_sdc_survive(round_trip):
    for a, b in zip(*round_trip, strict=True):
        assert (a.scenario_id, a.dt_s, a.current_index, a.targets, a.sdc) == (
            b.scenario_id,
            b.dt_s,
            b.current_index,
            b.targets,
            b.sdc,
        )
        assert b.source == "waymo"
        for ta, tb in zip(a.tracks, b.tracks, strict=True):
            assert (ta.id, ta.type) == (tb.id, tb.type)
            assert tb.length_m == pytest.approx(ta.length_m, abs=1e-5)
            np.testing.assert_array_equal(ta.valid, tb.valid)
            # positions are doubles in the proto, heading and velocity floats
            np.testing.assert_allclose(tb.states[:, :2], ta.states[:, :2], atol=1e-9)
            np.testing.assert_allclose(
                tb.states[:, 2:5], ta.states[:, 2:5], atol=2e-5 * max(1, np.abs(ta.states).max())
            )


def test_map_features_survive(round_trip):
    for a, b in zip(*round_trip, strict=True):
        la, lb = a.map.lanes, b.map.lanes
        assert [x.id for x in la] == [x.id for x in lb] and [x.type for x in la] == [x.type for x in lb]
        for x, y in zip(la, lb, strict=True):
            np.testing.assert_allclose(y.centerline, x.centerline, atol=1e-9)
            assert (x.predecessors, x.successors, x.left_neighbors, x.right_neighbors) == (
                y.predecessors,
                y.successors,
                y.left_neighbors,
                y.right_neighbors,
            )
            assert y.speed_limit_mps == pytest.approx(x.speed_limit_mps)
            assert y.width_m is None  # Waymo lanes carry no width
        assert [(p.id, p.type) for p in a.map.road_lines] == [(p.id, p.type) for p in b.map.road_lines]
        assert [(p.id, p.type) for p in a.map.road_edges] == [(p.id, p.type) for p in b.map.road_edges]
        assert [p.id for p in a.map.crosswalks] == [p.id for p in b.map.crosswalks]
        assert [p.id for p in a.map.driveways] == [p.id for p in b.map.driveways]
        assert b.map.drivable_areas == ()  # not in the Waymo format
        assert [(s.lane, s.state) for s in a.signals] == [(s.lane, s.state) for s in b.signals]


def test_non_decimal_ids_get_fresh_integer_ids():
    scene = generate_scene(3, SynthConfig())
    from dataclasses import replace

    renamed = replace(scene, tracks=(replace(scene.tracks[0], id="ego-car"), *scene.tracks[1:]))
    if scene.sdc == scene.tracks[0].id:
        renamed = replace(renamed, sdc="ego-car")
    renamed = replace(renamed, targets=tuple("ego-car" if t == scene.tracks[0].id else t for t in scene.targets))
    msg = scene_to_scenario(renamed)
    ids = [t.id for t in msg.tracks]
    assert len(set(ids)) == len(ids) and ids[0] == max(int(t.id) for t in scene.tracks[1:]) + 1


def test_synth_format_waymo_writes_shards(tmp_path):
    res = CliRunner().invoke(
        main, ["synth", "--format", "waymo", "-n", "5", "--seed", "7", "--scenes-per-file", "2", "-o", str(tmp_path)]
    )
    assert res.exit_code == 0, res.output
    files = sorted(tmp_path.iterdir())
    assert [f.name for f in files] == [f"synth.tfrecord-{k:05d}-of-00003" for k in range(3)]
    assert [count_records(f) for f in files] == [2, 2, 1]
    ids = [s.scenario_id for f in files for s in read_file(f)]
    assert ids == [f"synth-{seed:08d}" for seed in range(7, 12)]
    assert "in 3 TFRecord files" in res.output
