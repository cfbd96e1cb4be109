"""Scenes generated once per test session (generation is deterministic, so every run sees the same ones)."""

from __future__ import annotations

import pytest

from densetnt.synth import SynthConfig, generate_scene

N_SCENES = 24


@pytest.fixture(scope="session")
def scenes():
    """24 consecutive scenes from seed 1000 on 12 road networks (2 scenes per network), layouts mixed."""
    cfg = SynthConfig(scenes_per_map=2)
    return [generate_scene(1000 + k, cfg) for k in range(N_SCENES)]
