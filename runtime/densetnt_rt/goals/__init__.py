"""Goal candidates: dense sampling on the road surface (DenseTNT) and sparse lane anchors (TNT)."""

from densetnt_rt.goals.config import GoalConfig
from densetnt_rt.goals.sampler import GoalBatch, fallback_goals, sample_goals, sample_target_goals

__all__ = ["GoalBatch", "GoalConfig", "fallback_goals", "sample_goals", "sample_target_goals"]
