"""What a bundle needs besides the network: its agent type and the runtime configs it was trained with."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from densetnt.train.config import AGENT_TYPES, TrainConfig
from densetnt_rt.goals import GoalConfig
from densetnt_rt.pipeline import DecodeConfig
from densetnt_rt.vectorise import VectoriserConfig


@dataclass(frozen=True)
class BundleConfig:
    """agent_type: the targets the bundle predicts; vectoriser and goals: as in training; decode: how the
    runtime turns scores into K trajectories (goals per stage, NMS radii, K)."""

    agent_type: str = "vehicle"
    vectoriser: VectoriserConfig = field(default_factory=VectoriserConfig)
    goals: GoalConfig = field(default_factory=GoalConfig)
    decode: DecodeConfig = field(default_factory=DecodeConfig)

    def __post_init__(self) -> None:
        if self.agent_type not in AGENT_TYPES:
            raise ValueError(f"agent_type must be one of {list(AGENT_TYPES)}, got {self.agent_type!r}")

    @classmethod
    def from_train_config(cls, config: TrainConfig, decode_overrides: list[str] | None = None) -> BundleConfig:
        """The data section of a training config, with its ``decode`` overrides plus ``decode_overrides``
        (``KEY=VALUE`` strings, as ``densetnt eval --set``)."""
        d = config.data
        return cls(
            agent_type=d.agent_type,
            vectoriser=d.vectoriser,
            goals=d.goals,
            decode=_decode(dict(config.decode), decode_overrides),
        )

    @classmethod
    def from_manifest(cls, manifest, decode_overrides: list[str] | None = None) -> BundleConfig:
        """The configs of an exported bundle (a :class:`~densetnt_rt.model.manifest.Manifest`), its decode section
        plus ``decode_overrides``."""
        return cls(
            agent_type=manifest.agent_type,
            vectoriser=manifest.vectoriser,
            goals=manifest.goals,
            decode=_decode(manifest.decode.to_dict(), decode_overrides),
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "agent_type": self.agent_type,
            "vectoriser": self.vectoriser.to_dict(),
            "goals": self.goals.to_dict(),
            "decode": self.decode.to_dict(),
        }


def _decode(section: dict[str, Any], overrides: list[str] | None) -> DecodeConfig:
    """A decode section with ``KEY=VALUE`` overrides applied (as ``densetnt eval --set``), checked."""
    from densetnt.train.config import apply_overrides
    from densetnt.train.typed import build

    return build(DecodeConfig, apply_overrides(section, list(overrides or [])), "decode")
