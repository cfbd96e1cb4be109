"""Training configuration: typed dataclasses with to_dict/from_dict, YAML files and dotted ``--set`` overrides.

``TrainConfig.from_dict(cfg.to_dict()) == cfg``; the dict is stored in every checkpoint, so a checkpoint alone
rebuilds its model, data pipeline and optimiser.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml

from densetnt.model.config import ModelConfig
from densetnt.train.augment import AugmentConfig
from densetnt.train.typed import build
from densetnt_rt.errors import ConfigError
from densetnt_rt.goals import GoalConfig
from densetnt_rt.scene.model import PREDICTED_TYPES
from densetnt_rt.vectorise import VectoriserConfig

AGENT_TYPES = PREDICTED_TYPES  # one model per type
CACHE_VERSION = 3  # the layout of cached samples; part of the cache key, so another version is a new cache


@dataclass(frozen=True)
class DataConfig:
    """Where samples come from. source "files": directories of densetnt.scene/1 files (``train_dir``,
    ``val_dir``), vectorised once into ``cache_dir`` (small sets, fully shuffled); directories holding Waymo
    TFRecords or Argoverse 2 scenario folders are always streamed. source "stream": every input streamed
    (:mod:`densetnt.train.streaming`: sharded by file over ranks and workers, shuffled within chunks of
    ``shuffle_buffer_scenes`` scenes, no preprocessing); source "synth": scenes generated on the fly from seeds
    (``synth`` holds SynthConfig overrides).
    Samples are the targets of ``agent_type``. ``goals`` defaults to GoalConfig.for_agent_type(agent_type);
    goals.mode = "sparse" trains the TNT baseline (lane anchors) with the same model.
    ``train_max_goals`` > 0 scores at most that many candidates per training target (a sampled softmax: the
    candidates nearest the true goals, their closest neighbours and a fixed random rest); validation and
    deployment always score every candidate. ``augment``: training-time map augmentation (AugmentConfig)."""

    agent_type: str = "vehicle"
    source: Literal["files", "stream", "synth"] = "files"
    train_dir: str | None = None
    val_dir: str | None = None
    cache_dir: str | None = None
    synth_train_scenes: int = 512
    synth_val_scenes: int = 64
    synth_seed: int = 0
    synth: dict[str, Any] = field(default_factory=dict)
    num_workers: int = 0
    shuffle_buffer_scenes: int = 32
    train_max_goals: int = 0
    vectoriser: VectoriserConfig = field(default_factory=VectoriserConfig)
    goals: GoalConfig = field(default_factory=GoalConfig)
    augment: AugmentConfig = field(default_factory=AugmentConfig)

    def __post_init__(self) -> None:
        if self.agent_type not in AGENT_TYPES:
            raise ConfigError(f"data.agent_type: expected one of {list(AGENT_TYPES)}, got {self.agent_type!r}")
        if self.num_workers < 0:
            raise ConfigError("data.num_workers must be >= 0")
        if self.shuffle_buffer_scenes < 1:
            raise ConfigError("data.shuffle_buffer_scenes must be >= 1")
        if self.train_max_goals < 0 or 0 < self.train_max_goals < 64:
            raise ConfigError("data.train_max_goals must be 0 (all) or >= 64")

    def cache_key(self, model: ModelConfig) -> str:
        """Hash of everything that changes a cached sample (16 hex digits)."""
        doc = {
            "version": CACHE_VERSION,
            "agent_type": self.agent_type,
            "vectoriser": self.vectoriser.to_dict(),
            "goals": self.goals.to_dict(),
            "augment": self.augment.to_dict(),
            "future_steps": model.future_steps,
            "dt_s": model.dt_s,
            "horizons_s": list(model.horizons_s),
        }
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class OptimConfig:
    """Adam (the paper; "sgd" with ``momentum`` for ablations); the learning rate is multiplied by ``lr_gamma``
    every ``lr_step_epochs`` epochs. ``route_lr_factor``: a ``goal_route`` model's own weights (its route head and
    the scorer's route input, new in a warm start) learn at lr times this."""

    name: Literal["adam", "sgd"] = "adam"
    lr: float = 1e-3
    route_lr_factor: float = 1.0
    momentum: float = 0.0
    lr_step_epochs: int = 5
    lr_gamma: float = 0.3
    weight_decay: float = 0.0
    grad_clip_norm: float = 0.0


@dataclass(frozen=True)
class LossConfig:
    """Total = goal_weight * sum of the three stage cross-entropies + completion_weight * smooth-L1 (+ route_weight *
    the sum of the three element-distribution cross-entropies of a ``goal_route`` model)."""

    goal_weight: float = 1.0
    route_weight: float = 1.0
    completion_weight: float = 1.0
    smooth_l1_beta_m: float = 1.0


@dataclass(frozen=True)
class TrainConfig:
    """The whole recipe. ``batch_size`` is the global batch per optimizer step (split over the DDP ranks);
    each rank runs it in chunks of ``micro_batch_size`` targets with gradient accumulation (0: no chunking),
    which bounds memory without changing the recipe. ``max_val_scenes`` validation scenes are also decoded by
    the runtime pipeline each epoch (0: teacher-forced validation only); ``decode`` holds DecodeConfig
    overrides for that. ``init_weights``: a checkpoint (``.pt``) or a bundle's ``weights.npz`` whose weights
    start the run (fine-tuning; the optimiser starts fresh); ignored on ``--resume``.
    ``precision`` "bf16" runs forward and loss under bfloat16 autocast (CPU and CUDA; weights, gradients and the
    optimiser stay float32). ``checkpoint_every_steps`` > 0 also writes ``checkpoint.pt`` every that many
    optimizer steps, with the data loaders' positions, so ``--resume`` continues mid-epoch exactly;
    ``max_steps`` > 0 stops (with such a checkpoint) after that many steps in all. ``dist_timeout_s`` bounds
    every collective under DDP (no rank waits for preprocessing any more; the longest wait is the main rank's
    end-of-epoch decoding of ``max_val_scenes`` scenes)."""

    model: ModelConfig = field(default_factory=ModelConfig)
    data: DataConfig = field(default_factory=DataConfig)
    optim: OptimConfig = field(default_factory=OptimConfig)
    loss: LossConfig = field(default_factory=LossConfig)
    epochs: int = 16
    batch_size: int = 64
    micro_batch_size: int = 0
    seed: int = 0
    device: str = "cpu"
    out_dir: str = "runs/vehicle"
    log_every_steps: int = 10
    max_val_scenes: int = 32
    decode: dict[str, Any] = field(default_factory=dict)
    tensorboard: bool = False
    init_weights: str | None = None
    precision: Literal["fp32", "bf16"] = "fp32"
    checkpoint_every_steps: int = 0
    max_steps: int = 0
    dist_timeout_s: float = 1800.0

    def __post_init__(self) -> None:
        if self.epochs < 1 or self.batch_size < 1 or self.log_every_steps < 1:
            raise ConfigError("epochs, batch_size and log_every_steps must be >= 1")
        if self.checkpoint_every_steps < 0 or self.max_steps < 0:
            raise ConfigError("checkpoint_every_steps and max_steps must be >= 0 (0: off)")
        if self.dist_timeout_s <= 0:
            raise ConfigError("dist_timeout_s must be positive")
        if self.micro_batch_size < 0:
            raise ConfigError("micro_batch_size must be >= 0 (0: the whole per-rank batch at once)")
        frame = {"target": "target", "scene": "polyline"}[self.model.encoder]
        if self.data.vectoriser.frame != frame:
            raise ConfigError(
                f"model.encoder={self.model.encoder} reads vectors in {frame} frames: set data.vectoriser.frame={frame}"
            )
        if (self.model.goal_route == "lane") != self.data.vectoriser.lane_route:
            raise ConfigError(
                "model.goal_route=lane and data.vectoriser.lane_route=true go together: one reads what the other writes"
            )

    def per_rank_batch(self, world_size: int) -> tuple[int, int]:
        """(micro-batch size, micro-batches per optimizer step) of one of ``world_size`` ranks."""
        per_rank = max(1, -(-self.batch_size // world_size))
        micro = min(per_rank, self.micro_batch_size or per_rank)
        return micro, -(-per_rank // micro)

    def to_dict(self) -> dict[str, Any]:
        return _plain(dataclasses.asdict(self))

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrainConfig:
        d = dict(d)
        data = dict(d.get("data") or {})
        agent = data.get("agent_type", DataConfig.agent_type)
        if agent in AGENT_TYPES:  # goal defaults follow the agent type; given keys override them
            base = GoalConfig.for_agent_type(agent).to_dict()
            data["goals"] = {**base, **(data.get("goals") or {})}
        d["data"] = data
        return build(cls, d)


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def apply_overrides(d: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply MTR-style ``key.sub=value`` overrides to a nested dict (values parsed as YAML, then typed by
    :meth:`TrainConfig.from_dict`). Returns a new dict."""
    out = json.loads(json.dumps(d))
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE, e.g. optim.lr=3e-4")
        node = out
        *parents, leaf = key.strip().split(".")
        for p in parents:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(f"--set {item!r}: {p!r} is not a section")
        node[leaf] = yaml.safe_load(raw) if raw.strip() else ""
    return out


def load_config(
    path: str | Path | None, overrides: list[str] | None = None, base: dict[str, Any] | None = None
) -> TrainConfig:
    """A YAML file (or ``base``) with overrides on top. A missing/invalid file is a ConfigError."""
    d: dict[str, Any] = dict(base or {})
    if path is not None:
        try:
            doc = yaml.safe_load(Path(path).read_text()) or {}
        except (OSError, yaml.YAMLError) as e:
            raise ConfigError(f"{path}: cannot read config ({e})") from None
        if not isinstance(doc, dict):
            raise ConfigError(f"{path}: expected a mapping at the top level")
        d = _merge(d, doc)
    return TrainConfig.from_dict(apply_overrides(d, overrides or []))


def _merge(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    out = dict(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def save_config(cfg: TrainConfig, path: str | Path) -> None:
    from densetnt_rt.atomic import atomic_write_text

    atomic_write_text(path, yaml.safe_dump(cfg.to_dict(), sort_keys=False))
