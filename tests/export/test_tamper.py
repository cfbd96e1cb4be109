"""A modified bundle is refused by the runtime with a ModelError that says why."""

from __future__ import annotations

import json
import shutil

import pytest

from densetnt_rt.errors import ModelError
from densetnt_rt.model.manifest import sha256_file
from densetnt_rt.predictor import Predictor


@pytest.fixture
def copy(bundle, tmp_path):
    dst = tmp_path / "vehicle"
    shutil.copytree(bundle, dst)
    return dst


def _edit(folder, change) -> None:
    doc = json.loads((folder / "model.json").read_text())
    change(doc)
    (folder / "model.json").write_text(json.dumps(doc))


def test_the_untouched_copy_loads(copy):
    predictor = Predictor.load(copy)  # the control: the tampering below, not the copying, makes the others fail
    assert list(predictor.models) == ["vehicle"]
    assert predictor.models["vehicle"].info["graphs"]["encoder"]["sha256"] == sha256_file(copy / "encoder.onnx")


def test_a_flipped_byte_in_the_encoder_is_a_sha256_error(copy):
    path = copy / "encoder.onnx"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))
    with pytest.raises(ModelError, match="sha256"):
        Predictor.load(copy)


def test_an_unknown_schema_is_refused(copy):
    _edit(copy, lambda d: d.update(schema="densetnt.bundle/99"))
    with pytest.raises(ModelError, match="schema"):
        Predictor.load(copy)


def test_a_graph_with_another_signature_is_refused(copy):
    shutil.copy(copy / "encoder.onnx", copy / "completer.onnx")
    _edit(copy, lambda d: d["graphs"]["completer"].update(sha256=sha256_file(copy / "completer.onnx")))
    with pytest.raises(ModelError, match="signature"):
        Predictor.load(copy)


def test_a_manifest_whose_input_dtype_was_edited_is_refused(copy):
    def change(d):
        d["graphs"]["goal_scorer"]["inputs"][0]["dtype"] = "float32"  # stage is int64 in the graph

    _edit(copy, change)
    with pytest.raises(ModelError, match="signature"):
        Predictor.load(copy)
