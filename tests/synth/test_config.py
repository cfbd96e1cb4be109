"""SynthConfig: dict round trip and clear errors for bad values."""

from __future__ import annotations

import re

import pytest

from densetnt.synth import SynthConfig
from densetnt_rt.errors import ConfigError


def test_round_trip_through_dict():
    cfg = SynthConfig(map_seed=4, scenes_per_map=2)
    d = cfg.to_dict()
    assert d["map"]["lane_width_m"] == [3.0, 3.9]
    assert SynthConfig.from_dict(d) == cfg


def test_partial_dict_keeps_defaults():
    cfg = SynthConfig.from_dict({"traffic": {"p_lane_change": 0.5}, "observe": {"range_m": [50, 60]}})
    assert cfg.traffic.p_lane_change == 0.5
    assert cfg.observe.range_m == (50.0, 60.0)
    assert cfg.map == SynthConfig().map


@pytest.mark.parametrize(
    "bad, message",
    [
        ({"nope": 1}, "synth: unknown keys ['nope']"),
        ({"map": {"layout_weights": {"spaghetti": 1.0}}}, "synth.map.layout_weights: unknown layouts ['spaghetti']"),
        ({"map": {"lane_width_m": [1.0, 2.0]}}, "synth.map.lane_width_m must satisfy 2 <= low <= high <= 6"),
        ({"observe": {"current_index": 200}}, "synth.observe: need 0 <= current_index < num_steps"),
        ({"targets": {"max_targets": 0}}, "synth.targets.max_targets must be in 1..32"),
        ({"observe": {"range_m": [1, 2, 3]}}, "synth.observe.range_m: expected a list of 2 numbers"),
        ({"scenes_per_map": 0}, "synth.scenes_per_map must be >= 1"),
    ],
)
def test_bad_values_raise_config_error(bad, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        SynthConfig.from_dict(bad)
