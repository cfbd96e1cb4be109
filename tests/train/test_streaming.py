"""The streaming dataset: disjoint shards over ranks and DataLoader workers that together hold every sample once,
an order fixed per epoch and changing between epochs, and a state that resumes sample for sample."""

from __future__ import annotations

from collections import Counter

import pytest
from torch.utils.data import DataLoader

from densetnt.model.config import ModelConfig
from densetnt.train.config import DataConfig
from densetnt.train.samples import training_targets
from densetnt.train.streaming import StreamingDataset
from densetnt_rt.readers.inputs import find_inputs_under, iter_input
from tests.train.streams import write_tfrecords

DATA = DataConfig(agent_type="vehicle", source="stream")
MODEL = ModelConfig(hidden_size=16)


@pytest.fixture(scope="module")
def tfrecords(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tf")
    write_tfrecords(folder, files=5, per_file=2)
    return find_inputs_under(folder)


def keys(samples) -> list[tuple[str, str]]:
    return [(s.scene_id, s.target_id) for s in samples]


def dataset(inputs, **kw) -> StreamingDataset:
    return StreamingDataset(inputs, DATA, MODEL, seed=kw.pop("seed", 0), buffer_scenes=kw.pop("buffer", 3), **kw)


def all_targets(inputs) -> Counter:
    return Counter((s.scenario_id, t) for p in inputs for _, s in iter_input(p) for t in training_targets(s, "vehicle"))


def test_ranks_and_workers_read_disjoint_shards_that_cover_everything(tfrecords):
    seen: Counter = Counter()
    for rank in range(2):
        ds = dataset(tfrecords, rank=rank, world_size=2)
        loader = DataLoader(ds, batch_size=None, num_workers=2)
        mine = keys(loader)
        assert mine, f"rank {rank} got nothing"
        seen.update(mine)
    assert seen == all_targets(tfrecords)  # every target exactly once over 2 ranks x 2 workers


def test_order_is_fixed_per_epoch_and_changes_between_epochs(tfrecords):
    a, b = dataset(tfrecords), dataset(tfrecords)
    first = keys(a)
    assert keys(b) == first
    a.set_epoch(1)
    second = keys(a)
    assert second != first and Counter(second) == Counter(first)


def test_state_resumes_sample_for_sample(tfrecords):
    straight = keys(dataset(tfrecords))
    for cut in (1, 4, len(straight) - 1):
        ds = dataset(tfrecords)
        it = iter(ds)
        head = [next(it) for _ in range(cut)]
        state = ds.state_dict()
        resumed = dataset(tfrecords)
        resumed.load_state_dict(state)
        assert keys(head) + keys(resumed) == straight, cut


def test_a_resumed_stream_resumes_again_inside_the_same_chunk(tfrecords):
    straight = keys(dataset(tfrecords, buffer=5))
    ds = dataset(tfrecords, buffer=5)
    it = iter(ds)
    head = [next(it) for _ in range(2)]
    twice = dataset(tfrecords, buffer=5)
    twice.load_state_dict(ds.state_dict())
    it = iter(twice)
    middle = [next(it) for _ in range(2)]
    last = dataset(tfrecords, buffer=5)
    last.load_state_dict(twice.state_dict())
    assert keys(head) + keys(middle) + keys(last) == straight


def test_validation_streams_in_file_order_without_shuffling(tfrecords):
    ds = dataset(tfrecords, shuffle=False)
    expected = [(s.scenario_id, t) for p in tfrecords for _, s in iter_input(p) for t in training_targets(s, "vehicle")]
    assert keys(ds) == expected


def test_finds_tfrecords_scene_files_and_nothing_else(tmp_path, tfrecords):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "a.tfrecord-00000-of-00001").write_bytes(tfrecords[0].read_bytes())
    (tmp_path / "notes.txt").write_text("x")
    assert [p.name for p in find_inputs_under(tmp_path)] == ["a.tfrecord-00000-of-00001"]
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="no Waymo TFRecords"):
        find_inputs_under(tmp_path / "empty")


def test_tfrecords_always_stream_scene_files_only_when_asked(tmp_path, tfrecords):
    from densetnt.train.config import TrainConfig
    from densetnt.train.datasets import streams
    from densetnt_rt.scene import save_scene

    _, scene = next(iter_input(tfrecords[0]))
    save_scene(scene, tmp_path / "scenes" / "a.json.gz")
    files, stream = TrainConfig(), TrainConfig(data=DataConfig(source="stream"))
    scenes = find_inputs_under(tmp_path / "scenes")
    assert streams(files, find_inputs_under(tfrecords[0].parent)) and streams(stream, scenes)
    assert not streams(files, scenes)
