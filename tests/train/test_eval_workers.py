"""``densetnt eval --workers 2`` gives exactly the metrics of one worker (the scenes split over processes, the
per-scene metric records replayed in input order), on TFRecords and scene files alike, and splits evenly."""

from __future__ import annotations

import json
import math
import subprocess
import sys

from click.testing import CliRunner

from densetnt.cli import main
from densetnt.train.eval_workers import make_chunks
from densetnt_rt.evaluation import evaluate_predictor
from densetnt_rt.predictor import Predictor
from densetnt_rt.readers.inputs import find_inputs_under
from densetnt_rt.readers.waymo import read_file
from densetnt_rt.scene import save_scene
from tests.train.streams import write_tfrecords

PACK = "runtime/densetnt_rt/models/default"


def same(a, b) -> bool:
    """Equal, NaN equal to NaN (a metric with no finite value is NaN in both)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def _eval(data, out, *extra: str) -> dict:
    res = CliRunner().invoke(main, ["eval", PACK, "--data", str(data), "-o", str(out), *extra])
    assert res.exit_code == 0, res.output
    return json.loads(out.read_text())


def test_two_workers_equal_one_exactly(tmp_path):
    files = write_tfrecords(tmp_path / "data", files=2, per_file=3, first_seed=200_000)
    scene = next(read_file(files[0]))
    save_scene(scene, tmp_path / "data" / "one.json.gz")  # a scene file among the TFRecords
    one = _eval(tmp_path / "data", tmp_path / "one.json", "--workers", "1")
    two = _eval(tmp_path / "data", tmp_path / "two.json", "--workers", "2")
    assert one["scenes"] == two["scenes"] == 7 and two["workers"] == 2
    assert one["targets"] == two["targets"] and sum(one["targets"].values()) > 0
    assert same(one["metrics"], two["metrics"])  # exactly, every key, every type


def test_one_worker_equals_scoring_the_scenes_in_one_loop(tmp_path):
    files = write_tfrecords(tmp_path / "data", files=1, per_file=2, first_seed=200_010)
    report = _eval(tmp_path / "data", tmp_path / "m.json")
    predictor = Predictor.load(PACK, threads=2)
    table, counts = evaluate_predictor(predictor, read_file(files[0]), ["vehicle", "pedestrian", "cyclist"])
    assert report["targets"] == counts
    assert same(json.loads(json.dumps(table, default=float)), report["metrics"])


def test_chunks_cover_the_first_scenes_in_order(tmp_path):
    write_tfrecords(tmp_path / "data", files=3, per_file=3, first_seed=200_020)
    inputs = find_inputs_under(tmp_path / "data")
    chunks = make_chunks(inputs, max_scenes=7, workers=2)
    covered = [(c.index, r) for c in chunks for r in range(c.start, c.stop)]
    assert covered == [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2), (2, 0)]
    assert max(c.stop - c.start for c in chunks) == 1  # 7 scenes over 16 x 2 chunks


def test_a_pack_worker_loads_without_torch():
    """What each ``--workers`` process imports for an ONNX pack (the worker function and the loader) keeps torch
    out: torch would add 1.6 s of start-up to every worker."""
    code = (
        "import sys; import densetnt.train.eval_workers; import densetnt.commands.evaluate as ev; "
        f"ev.load_predictor({PACK!r}, [], 'cpu', 1); "
        "sys.exit(3 if 'torch' in sys.modules else 0)"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:] or "torch was imported"
