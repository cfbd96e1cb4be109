"""Datasets (scene files through the cache, or on-the-fly synthetic scenes), padding collate and loaders."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, IterableDataset, Sampler

from densetnt.model.config import ModelConfig
from densetnt.train.cache import build_cache, cache_path, load_cached, open_cached
from densetnt.train.config import DataConfig
from densetnt.train.samples import Sample, num_samples, sample_at, scene_samples, subsample_goals


class SceneFileDataset(Dataset):
    """The training targets of a list of scene files, one item per target.

    With ``cache_dir`` every scene is vectorised once into the cache (on construction) and items are read back
    from it (the last file stays open; an item decompresses only its own arrays); without, all samples are
    held in memory.
    """

    def __init__(
        self,
        files: list[Path],
        data: DataConfig,
        model: ModelConfig,
        cache_dir: str | Path | None,
        workers: int = 0,
        max_goals: int = 0,
    ) -> None:
        self.files, self.data, self.model, self.cache_dir = list(files), data, model, cache_dir
        self.max_goals = max_goals
        if cache_dir is None:
            self._memory = [load_cached(f, data, model, None) for f in self.files]
            counts = [num_samples(a) for a in self._memory]
        else:
            self._memory = None
            counts = build_cache(self.files, data, model, cache_dir, workers)
        self.index = [(i, b) for i, n in enumerate(counts) for b in range(n)]
        self._key = data.cache_key(model)
        self._open: tuple[int, Mapping[str, np.ndarray]] | None = None

    def __len__(self) -> int:
        return len(self.index)

    def __getstate__(self) -> dict:  # DataLoader workers open their own files
        return {**self.__dict__, "_open": None}

    def _arrays(self, i: int) -> Mapping[str, np.ndarray]:
        if self._memory is not None:
            return self._memory[i]
        if self._open is None or self._open[0] != i:
            if self._open is not None:
                self._open[1].close()
            path = cache_path(self.cache_dir, self._key, self.files[i])
            self._open = (i, open_cached(path))
        return self._open[1]

    def __getitem__(self, k: int) -> Sample:
        i, b = self.index[k]
        return subsample_goals(sample_at(self._arrays(i), b, self.model), self.max_goals, seed=k)


class SynthDataset(Dataset):
    """Item i: the first target of ``data.agent_type`` of the synthetic scene with seed ``seed + i``."""

    def __init__(self, data: DataConfig, model: ModelConfig, num_scenes: int, seed: int, max_goals: int = 0) -> None:
        from densetnt.synth import SynthConfig

        self.data, self.model, self.num_scenes, self.seed = data, model, num_scenes, seed
        self.max_goals = max_goals
        self.synth = SynthConfig.from_dict(data.synth)

    def __len__(self) -> int:
        return self.num_scenes

    def scene(self, i: int):
        from densetnt.synth import generate_scene

        return generate_scene(self.seed + i, self.synth, target_type=self.data.agent_type)

    def __getitem__(self, i: int) -> Sample:
        arrays = scene_samples(self.scene(i), self.data, self.model)
        if num_samples(arrays) == 0:
            raise ValueError(f"synthetic scene {self.seed + i} has no {self.data.agent_type} target with a future")
        return subsample_goals(sample_at(arrays, 0, self.model), self.max_goals, seed=self.seed + i)


@dataclass
class Batch:
    """Padded tensors: vectors (B, P, V, F), vector_mask (B, P, V), polyline_mask (B, P), poses (B, P, 4),
    goals (B, G, 2),
    goal_mask (B, G), future (B, T, 2), future_valid (B, T), true_goals (B, S, 2), true_goal_valid (B, S);
    routes (B, P, R) the polylines' lane route features (a ``lane_route`` vectoriser's samples), else None."""

    vectors: torch.Tensor
    vector_mask: torch.Tensor
    polyline_mask: torch.Tensor
    poses: torch.Tensor
    goals: torch.Tensor
    goal_mask: torch.Tensor
    future: torch.Tensor
    future_valid: torch.Tensor
    true_goals: torch.Tensor
    true_goal_valid: torch.Tensor
    routes: torch.Tensor | None = None

    @property
    def size(self) -> int:
        return int(self.vectors.shape[0])

    def to(self, device: torch.device | str) -> Batch:
        return Batch(
            **{f.name: _maybe(getattr(self, f.name), lambda t: t.to(device, non_blocking=True)) for f in fields(self)}
        )

    def pin_memory(self) -> Batch:
        return Batch(**{f.name: _maybe(getattr(self, f.name), lambda t: t.pin_memory()) for f in fields(self)})

    def model_inputs(self) -> tuple[torch.Tensor, ...]:
        """The arguments of :meth:`DenseTNT.forward`."""
        return (
            self.vectors,
            self.vector_mask,
            self.polyline_mask,
            self.goals,
            self.goal_mask,
            self.true_goals,
            self.true_goal_valid,
            self.poses,
            self.routes,
        )


def _maybe(t: torch.Tensor | None, f):
    return None if t is None else f(t)


def _pad(arrays: list[np.ndarray], dtype) -> torch.Tensor:
    """Stack arrays that differ in their first axis, zero-padded to the longest: (B, N_max, ...)."""
    n = max(1, max(len(a) for a in arrays))
    out = np.zeros((len(arrays), n, *arrays[0].shape[1:]), dtype=dtype)
    for b, a in enumerate(arrays):
        out[b, : len(a)] = a
    return torch.from_numpy(out)


def collate(samples: list[Sample]) -> Batch:
    vector_mask = _pad([s.vector_mask for s in samples], bool)
    return Batch(
        vectors=_pad([s.vectors for s in samples], np.float32),
        vector_mask=vector_mask,
        polyline_mask=vector_mask.any(dim=-1),
        poses=_pad([s.poses for s in samples], np.float32),
        goals=_pad([s.goals for s in samples], np.float32),
        goal_mask=_pad([np.ones(len(s.goals), bool) for s in samples], bool),
        future=torch.from_numpy(np.stack([s.future for s in samples])),
        future_valid=torch.from_numpy(np.stack([s.future_valid for s in samples])),
        true_goals=torch.from_numpy(np.stack([s.true_goals for s in samples])),
        true_goal_valid=torch.from_numpy(np.stack([s.true_goal_valid for s in samples])),
        routes=_routes(samples),
    )


def _routes(samples: list[Sample]) -> torch.Tensor | None:
    """(B, P, R) the samples' lane route features padded like their polylines, or None if they have none."""
    if all(s.routes is None for s in samples):
        return None
    if any(s.routes is None for s in samples):
        raise ValueError("a batch mixes samples with and without lane route features")
    return _pad([s.routes for s in samples], np.float32)


class ShardSampler(Sampler[int]):
    """Every ``world``-th index from ``rank``, in order, never padded (validation under DDP)."""

    def __init__(self, length: int, rank: int = 0, world: int = 1) -> None:
        self.ids = list(range(rank, length, world))

    def __iter__(self):
        return iter(self.ids)

    def __len__(self) -> int:
        return len(self.ids)


def make_loader(
    dataset: Dataset, batch_size: int, sampler: Sampler | None, workers: int, pin: bool = False, stateful: bool = False
) -> DataLoader:
    """Batches of ``dataset`` (``sampler`` None for a StreamingDataset). ``stateful``: torchdata's
    StatefulDataLoader, whose ``state_dict()`` (the sampler's or every worker's stream position) lets a run resume
    mid-epoch. Streams re-spawn their workers each epoch (a worker's copy of the dataset must see ``set_epoch``)."""
    iterable = isinstance(dataset, IterableDataset)
    kwargs = dict(
        batch_size=batch_size,
        sampler=sampler,
        num_workers=workers,
        collate_fn=collate,
        pin_memory=pin,
        persistent_workers=workers > 0 and not iterable,
        drop_last=False,
    )
    if stateful:
        from torchdata.stateful_dataloader import StatefulDataLoader

        with warnings.catch_warnings():  # torchdata 0.11 calls torch.set_vital, deprecated in torch 2.13
            warnings.filterwarnings("ignore", message=".*set_vital.*")
            return StatefulDataLoader(dataset, **kwargs)
    return DataLoader(dataset, **kwargs)
