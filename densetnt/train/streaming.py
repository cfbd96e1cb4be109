"""Training samples streamed straight from dataset files: Waymo Open Motion TFRecords, Argoverse 2 scenario folders
and scene files, with no preprocessing pass and no rank waiting for another.

Sharding: shard ``s`` of ``S = world_size * max(1, num_workers)`` (``s = rank * W + worker``) reads the inputs at
positions ``s, s + S, ...`` of the epoch's input order (the inputs shuffled with ``seed + epoch``), so ranks and
DataLoader workers read disjoint files from the first step. Shards differ in length by up to an input's worth of
samples; the trainer ends an epoch for every rank when the first rank runs out (:meth:`Trainer._batches`).

Shuffling: a shard reads ``buffer_scenes`` scenes at a time (a chunk), turns them into samples with the runtime's
vectoriser and goal sampler (:func:`~densetnt.train.samples.scene_samples`, one ``prepare_scene`` per scene for all
its targets) and yields them in a random order drawn from ``(seed, epoch, shard, chunk)``; with inputs reshuffled
every epoch, a sample's neighbours change from epoch to epoch while memory stays bounded by one chunk.

State (``state_dict`` / ``load_state_dict``, called by torchdata's ``StatefulDataLoader`` inside each worker):
the epoch, the input and record where the current chunk starts, the chunk's number and how many of its samples
were yielded. A resumed shard seeks to that record (TFRecord records before it are skipped by their length
headers), rebuilds the chunk and skips what was yielded: the continuation is the uninterrupted run's, sample for
sample.
"""

from __future__ import annotations

import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from torch.utils.data import IterableDataset, get_worker_info

from densetnt.model.config import ModelConfig
from densetnt.train.config import DataConfig
from densetnt.train.samples import Sample, num_samples, sample_at, scene_samples, subsample_goals
from densetnt_rt.readers.inputs import iter_input
from densetnt_rt.scene import Scene


@dataclass
class Cursor:
    """Where a shard is: the current chunk starts at record ``record`` of the shard's input ``input``; ``chunk``
    chunks came before it and ``yielded`` of its samples were handed out."""

    epoch: int = 0
    input: int = 0
    record: int = 0
    chunk: int = 0
    yielded: int = 0


def sample_seed(scene_id: str, target_id: str) -> int:
    """A seed fixed per (scene, target), the same in every process (unlike ``hash``)."""
    return zlib.crc32(f"{scene_id}\0{target_id}".encode())


class StreamingDataset(IterableDataset):
    """Samples of ``data.agent_type`` from ``inputs``, for one DDP rank (see the module docstring)."""

    def __init__(
        self,
        inputs: list[Path],
        data: DataConfig,
        model: ModelConfig,
        *,
        seed: int,
        rank: int = 0,
        world_size: int = 1,
        buffer_scenes: int = 32,
        shuffle: bool = True,
        max_goals: int = 0,
    ) -> None:
        self.inputs, self.data, self.model = list(inputs), data, model
        self.seed, self.rank, self.world_size = seed, rank, world_size
        self.buffer_scenes, self.shuffle, self.max_goals = buffer_scenes, shuffle, max_goals
        self.epoch = 0
        self._resume: Cursor | None = None
        self._cursor = Cursor()

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def shard(self) -> tuple[int, int]:
        """(this shard's index, number of shards) in the calling process (a DataLoader worker or the rank)."""
        info = get_worker_info()
        workers, worker = (info.num_workers, info.id) if info is not None else (1, 0)
        return self.rank * workers + worker, self.world_size * workers

    def shard_inputs(self, epoch: int) -> list[Path]:
        """This shard's inputs in ``epoch``, in reading order."""
        order = np.arange(len(self.inputs))
        if self.shuffle:
            order = np.random.default_rng([self.seed, epoch]).permutation(len(self.inputs))
        shard, shards = self.shard()
        return [self.inputs[i] for i in order[shard::shards]]

    def state_dict(self) -> dict[str, int]:
        return dict(vars(self._cursor))

    def load_state_dict(self, state: dict[str, int]) -> None:
        self._resume = Cursor(**state)

    def __iter__(self) -> Iterator[Sample]:
        cur = self._resume if self._resume is not None and self._resume.epoch == self.epoch else Cursor(self.epoch)
        self._resume = None
        self._cursor = cur
        files = self.shard_inputs(cur.epoch)
        while cur.input < len(files):
            samples, end = self._chunk(files, cur.input, cur.record)
            while cur.yielded < len(samples):  # a resumed chunk starts past what it had handed out
                cur.yielded += 1
                yield samples[cur.yielded - 1]
            cur.input, cur.record = end
            cur.chunk += 1
            cur.yielded = 0

    def _chunk(self, files: list[Path], input_at: int, record_at: int) -> tuple[list[Sample], tuple[int, int]]:
        """The samples of up to ``buffer_scenes`` scenes from (input, record) on, in the chunk's order, and the
        (input, record) where the next chunk starts."""
        samples: list[Sample] = []
        scenes = 0
        i, r = input_at, record_at
        while i < len(files) and scenes < self.buffer_scenes:
            stop = r + self.buffer_scenes - scenes
            n = 0
            for index, scene in iter_input(files[i], start=r, stop=stop):
                samples += self._samples(scene)
                n, r = n + 1, index + 1
            scenes += n
            if r < stop or n == 0:  # the input ended before the chunk was full
                i, r = i + 1, 0
        if self.shuffle:
            shard, _ = self.shard()
            rng = np.random.default_rng([self.seed, self._cursor.epoch, shard, self._cursor.chunk])
            samples = [samples[k] for k in rng.permutation(len(samples))]
        return samples, (i, r)

    def _samples(self, scene: Scene) -> list[Sample]:
        arrays = scene_samples(scene, self.data, self.model)
        out = []
        for b in range(num_samples(arrays)):
            s = sample_at(arrays, b, self.model)
            out.append(subsample_goals(s, self.max_goals, seed=sample_seed(s.scene_id, s.target_id)))
        return out
