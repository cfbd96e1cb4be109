"""Training: typed configs, datasets and cache, losses, the trainer (single process or DDP), checkpoints,
validation and pipeline evaluation."""

from densetnt.train.config import DataConfig, LossConfig, OptimConfig, TrainConfig, apply_overrides, load_config

__all__ = ["DataConfig", "LossConfig", "OptimConfig", "TrainConfig", "apply_overrides", "load_config"]
