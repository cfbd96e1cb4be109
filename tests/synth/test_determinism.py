"""Same seed and config -> the identical scene, whatever was generated before; different seeds differ."""

from __future__ import annotations

import numpy as np

from densetnt.synth import SynthConfig, generate_scene
from densetnt.synth.scene import generator
from densetnt_rt.scene import scene_to_dict


def test_same_seed_same_scene_even_with_a_cold_cache():
    cfg = SynthConfig()
    first = scene_to_dict(generate_scene(42, cfg))
    generate_scene(7, cfg)  # fills the cache with other networks
    generator._SITES.clear()
    again = scene_to_dict(generate_scene(42, cfg))
    assert first == again


def test_order_of_generation_does_not_matter():
    cfg = SynthConfig()
    generator._SITES.clear()
    a = [scene_to_dict(generate_scene(s, cfg)) for s in (100, 101, 102)]
    generator._SITES.clear()
    b = [scene_to_dict(generate_scene(s, cfg)) for s in (102, 100, 101)]
    assert a == [b[1], b[2], b[0]]


def test_different_seeds_give_different_scenes():
    cfg = SynthConfig()
    a, b = generate_scene(5, cfg), generate_scene(6, cfg)
    assert a.scenario_id != b.scenario_id
    assert scene_to_dict(a)["tracks"] != scene_to_dict(b)["tracks"]


def test_seeds_of_one_map_group_share_the_road_network():
    cfg = SynthConfig(scenes_per_map=4)
    starts = [{tuple(np.round(ln.centerline[0], 3)) for ln in generate_scene(s, cfg).map.lanes} for s in (8, 9, 12)]
    assert starts[0] & starts[1], "seeds 8 and 9 are in one map group: the same lanes"
    assert not starts[0] & starts[2], "seed 12 starts the next map group: a different network"


def test_map_seed_fixes_the_network_for_every_seed():
    cfg = SynthConfig(map_seed=3)
    starts = [{tuple(np.round(ln.centerline[0], 3)) for ln in generate_scene(s, cfg).map.lanes} for s in (1, 50)]
    assert starts[0] & starts[1]
