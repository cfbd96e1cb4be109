"""weights.npz: a bundle carries its torch weights, so the eager side of a comparison is rebuilt from it alone."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch

from densetnt_export.weights import WEIGHTS_FILE, model_from_bundle
from densetnt_rt.errors import ModelError


def test_the_bundle_rebuilds_the_exported_model_exactly(bundle, model):
    rebuilt = model_from_bundle(bundle)
    want, got = model.state_dict(), rebuilt.state_dict()
    assert want.keys() == got.keys()
    for k in want:
        assert torch.equal(want[k], got[k]), k
    doc = json.loads((bundle / "model.json").read_text())
    assert doc["weights"]["file"] == WEIGHTS_FILE
    assert doc["weights"]["parameters"] == sum(v.numel() for v in want.values())


@pytest.fixture()
def copy(bundle, tmp_path):
    out = tmp_path / "bundle"
    shutil.copytree(bundle, out)
    return out


def test_altered_weights_are_refused(copy):
    with np.load(copy / WEIGHTS_FILE) as z:
        state = {k: z[k] for k in z.files}
    state["scorer.out.bias"] = state["scorer.out.bias"] + 1.0
    with open(copy / WEIGHTS_FILE, "wb") as f:
        np.savez(f, **state)
    with pytest.raises(ModelError, match="weights.npz: sha256 does not match"):
        model_from_bundle(copy)


def test_a_bundle_without_weights_says_so(copy):
    doc = json.loads((copy / "model.json").read_text())
    del doc["weights"]
    (copy / "model.json").write_text(json.dumps(doc))
    with pytest.raises(ModelError, match="weights: no torch weights recorded"):
        model_from_bundle(copy)
