"""The torch weights of a bundle (``weights.npz``, the model's state dict as float32 numpy arrays), so that the
eager-PyTorch side of a comparison (parity, the latency benchmark) can be rebuilt from a shipped bundle alone.
The runtime never reads this file; model.json records its sha256."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
import torch

from densetnt.model import DenseTNT, ModelConfig
from densetnt_rt.atomic import atomic_write_bytes
from densetnt_rt.errors import ModelError
from densetnt_rt.model.manifest import MANIFEST, read_manifest, sha256_file

WEIGHTS_FILE = "weights.npz"


def write_weights(model: DenseTNT, folder: Path) -> dict[str, Any]:
    """Write ``folder/weights.npz``; returns its model.json entry (file, sha256, parameter count)."""
    state = {k: v.detach().cpu().numpy() for k, v in model.state_dict().items()}
    buf = io.BytesIO()
    np.savez(buf, **state)
    atomic_write_bytes(folder / WEIGHTS_FILE, buf.getvalue())
    return {
        "file": WEIGHTS_FILE,
        "sha256": sha256_file(folder / WEIGHTS_FILE),
        "parameters": int(sum(v.size for v in state.values())),
    }


def model_from_bundle(folder: str | Path) -> DenseTNT:
    """The eager torch model (eval mode) with a bundle's weights. A bundle without weights, or whose file is
    missing, altered or does not fit its model config, is a ModelError naming the file."""
    folder = Path(folder)
    raw = read_manifest(folder / MANIFEST).raw
    entry = raw.get("weights")
    if not isinstance(entry, dict) or "file" not in entry or "sha256" not in entry:
        raise ModelError(f"{folder / MANIFEST}: weights: no torch weights recorded (re-export the bundle)")
    path = folder / str(entry["file"])
    if not path.is_file():
        raise ModelError(f"{path}: weights file is missing")
    if sha256_file(path) != entry["sha256"]:
        raise ModelError(f"{path}: sha256 does not match model.json: the weights were modified or corrupted")
    model = DenseTNT(ModelConfig.from_dict(raw["model"]))
    with np.load(path) as z:
        state = {k: torch.from_numpy(z[k].copy()) for k in z.files}
    try:
        model.load_state_dict(state)
    except RuntimeError as e:
        raise ModelError(f"{path}: weights do not fit the model config ({str(e).splitlines()[0]})") from None
    return model.eval()
