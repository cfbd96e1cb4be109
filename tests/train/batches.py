"""A real collated batch of hand-made road scenes (vectorised and goal-sampled by the runtime)."""

from __future__ import annotations

from densetnt.train.config import TrainConfig
from densetnt.train.data import Batch, collate
from densetnt.train.samples import sample_at, scene_samples
from tests.train.scenes import road_scene


def road_batch(seeds=(0, 1, 2, 3), hidden: int = 16) -> tuple[Batch, TrainConfig]:
    cfg = TrainConfig.from_dict({"model": {"hidden_size": hidden}})
    samples = [sample_at(scene_samples(road_scene(s), cfg.data, cfg.model), 0, cfg.model) for s in seeds]
    return collate(samples), cfg
