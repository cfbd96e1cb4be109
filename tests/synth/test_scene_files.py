"""Generated scenes are valid ``densetnt.scene/1`` scenes with Waymo's time layout, and write_scenes writes them."""

from __future__ import annotations

import numpy as np

from densetnt.synth import SynthConfig, write_scenes
from densetnt_rt.scene import AGENT_TYPES, SIGNAL_STATES, load_scene, scene_from_dict, scene_to_dict


def test_round_trip_through_the_scene_format(scenes):
    for scene in scenes:
        doc = scene_to_dict(scene)
        back = scene_from_dict(doc, scene.scenario_id)
        assert scene_to_dict(back) == doc


def test_waymo_time_layout_targets_and_sdc(scenes):
    for scene in scenes:
        assert scene.dt_s == 0.1 and scene.current_index == 10 and scene.num_steps == 91
        assert 1 <= len(scene.targets) <= 8
        for tid in scene.targets:
            assert scene.track(tid).valid[10]
        sdc = scene.track(scene.sdc)
        assert sdc.type == "vehicle" and sdc.valid.all()
        assert scene.sdc not in scene.targets
        assert {t.type for t in scene.tracks} <= set(AGENT_TYPES)
        assert all(s.state in SIGNAL_STATES for s in scene.signals)


def test_invalid_states_are_zero_and_valid_flags_binary(scenes):
    for scene in scenes:
        for t in scene.tracks:
            assert set(np.unique(t.states[:, 5])) <= {0.0, 1.0}
            assert not t.states[~t.valid].any()


def test_world_frame_is_moved_far_from_the_origin(scenes):
    centres = np.array([s.track(s.sdc).states[10, :2] for s in scenes])
    assert np.abs(centres).max() > 1000.0, "maps sit at arbitrary offsets, like real map frames"
    headings = np.array([s.track(s.sdc).states[10, 2] for s in scenes])
    assert np.ptp(headings) > 1.0


def test_write_scenes_writes_loadable_gzip_files(tmp_path):
    paths = write_scenes(tmp_path / "out", 3, seed=500, cfg=SynthConfig())
    assert [p.name for p in paths] == ["synth-00000500.json.gz", "synth-00000501.json.gz", "synth-00000502.json.gz"]
    for p in paths:
        assert p.read_bytes()[:2] == b"\x1f\x8b"
        scene = load_scene(p)
        assert scene.scenario_id.startswith("synth-00000")
    assert not list((tmp_path / "out").glob(".*.tmp")), "no temporary files left behind"
