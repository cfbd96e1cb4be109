"""A synthetic traffic world for training: junctions, lanes, IDM traffic, pedestrians, cyclists, tracker noise.

``generate_scene(seed, cfg)`` returns one Waymo-like :class:`~densetnt_rt.scene.Scene` (91 steps at 10 Hz,
current index 10); the same seed and config always give the same scene.
"""

from densetnt.synth.config import TEST_SEED, TRAIN_SEED, VAL_SEED, SynthConfig
from densetnt.synth.scene.generator import generate_scene, iter_scenes, write_scenes

__all__ = ["TEST_SEED", "TRAIN_SEED", "VAL_SEED", "SynthConfig", "generate_scene", "iter_scenes", "write_scenes"]
