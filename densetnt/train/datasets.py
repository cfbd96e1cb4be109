"""The train / validation datasets a :class:`TrainConfig` asks for, and the validation scenes for decoding."""

from __future__ import annotations

from itertools import islice
from pathlib import Path

from densetnt.train.cache import find_scene_files
from densetnt.train.config import TrainConfig
from densetnt.train.data import SceneFileDataset, SynthDataset
from densetnt.train.distributed import DistInfo, barrier
from densetnt.train.streaming import StreamingDataset
from densetnt_rt.readers.inputs import find_inputs_under, iter_input, kind
from densetnt_rt.scene import Scene


def cache_dir(cfg: TrainConfig) -> Path:
    return Path(cfg.data.cache_dir) if cfg.data.cache_dir else Path(cfg.out_dir) / "cache"


def _file_dataset(path: str, cfg: TrainConfig, info: DistInfo, max_goals: int = 0) -> SceneFileDataset:
    """Rank 0 fills the cache first; the other ranks then read it."""
    files = find_scene_files(path)
    make = lambda: SceneFileDataset(  # noqa: E731
        files, cfg.data, cfg.model, cache_dir(cfg), cfg.data.num_workers, max_goals
    )
    if info.is_main:
        ds = make()
        barrier(info)
    else:
        barrier(info)
        ds = make()
    return ds


def streams(cfg: TrainConfig, inputs: list[Path]) -> bool:
    """Whether ``inputs`` are streamed: source "stream", or any input that is not a scene file."""
    return cfg.data.source == "stream" or any(kind(p) != "scene" for p in inputs)


def _stream_dataset(inputs: list[Path], cfg: TrainConfig, info: DistInfo, train: bool) -> StreamingDataset:
    d = cfg.data
    return StreamingDataset(
        inputs,
        d,
        cfg.model,
        seed=cfg.seed,
        rank=info.rank,
        world_size=info.world_size,
        buffer_scenes=d.shuffle_buffer_scenes,
        shuffle=train,
        max_goals=d.train_max_goals if train else 0,
    )


def build_datasets(cfg: TrainConfig, info: DistInfo):
    """(train, validation or None) for ``cfg.data.source``: map-style datasets, or StreamingDatasets."""
    d = cfg.data
    if d.source == "synth":
        train = SynthDataset(d, cfg.model, d.synth_train_scenes, d.synth_seed, d.train_max_goals)
        val = SynthDataset(d, cfg.model, d.synth_val_scenes, d.synth_seed + d.synth_train_scenes)
        return train, (val if d.synth_val_scenes > 0 else None)
    if not d.train_dir:
        raise ValueError("data.train_dir is required when data.source is 'files' (or use data.source=synth)")
    inputs = find_inputs_under(d.train_dir)
    if streams(cfg, inputs):
        train = _stream_dataset(inputs, cfg, info, train=True)
    else:
        train = _file_dataset(d.train_dir, cfg, info, d.train_max_goals)
        if len(train) == 0:
            raise ValueError(f"{d.train_dir}: no {d.agent_type} target with a future in these scenes")
    val = None
    if d.val_dir:
        val_inputs = find_inputs_under(d.val_dir)
        if streams(cfg, val_inputs):
            val = _stream_dataset(val_inputs, cfg, info, train=False)
        else:
            val = _file_dataset(d.val_dir, cfg, info)
    return train, val


def validation_scenes(cfg: TrainConfig) -> list[Scene]:
    """Up to ``cfg.max_val_scenes`` validation scenes (with ground truth) for the pipeline metrics."""
    n, d = cfg.max_val_scenes, cfg.data
    if n <= 0:
        return []
    if d.source == "synth":
        if d.synth_val_scenes <= 0:
            return []
        ds = SynthDataset(d, cfg.model, min(n, d.synth_val_scenes), d.synth_seed + d.synth_train_scenes)
        return [ds.scene(i) for i in range(len(ds))]
    if not d.val_dir:
        return []
    every = (scene for path in find_inputs_under(d.val_dir) for _, scene in iter_input(path))
    return list(islice(every, n))
