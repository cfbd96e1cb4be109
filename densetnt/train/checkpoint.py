"""Checkpoints: config + model + optimizer + scheduler + RNG states + epoch, written atomically, read with
``torch.load(weights_only=True)`` (plain tensors and containers only, no pickled objects)."""

from __future__ import annotations

import io
import random
from pathlib import Path
from typing import Any

import numpy as np
import torch

from densetnt.model.config import ModelConfig
from densetnt.model.densetnt import DenseTNT
from densetnt.train.config import TrainConfig
from densetnt_rt.atomic import atomic_write_bytes
from densetnt_rt.errors import ModelError

CHECKPOINT_FORMAT = "densetnt.checkpoint/1"
LAST = "checkpoint.pt"
BEST = "best.pt"


def rng_state() -> dict[str, Any]:
    np_state = np.random.get_state()
    state = {
        "torch": torch.get_rng_state(),
        "python": random.getstate(),
        "numpy": {
            "keys": torch.from_numpy(np_state[1].astype(np.int64)),
            "pos": int(np_state[2]),
            "has_gauss": int(np_state[3]),
            "cached_gaussian": float(np_state[4]),
        },
    }
    if torch.cuda.is_available():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def set_rng_state(state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    random.setstate(_tuples(state["python"]))
    n = state["numpy"]
    keys = n["keys"].numpy().astype(np.uint32)
    np.random.set_state(("MT19937", keys, n["pos"], n["has_gauss"], n["cached_gaussian"]))
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


def _tuples(x: Any) -> Any:
    return tuple(_tuples(v) for v in x) if isinstance(x, (list, tuple)) else x


def save_checkpoint(
    path: str | Path,
    config: TrainConfig,
    model: torch.nn.Module,
    optimizer,
    scheduler,
    epoch: int,
    step: int,
    metrics: dict[str, float] | None = None,
    mid_epoch: list[dict[str, Any]] | None = None,
) -> None:
    """``epoch`` is the number of completed epochs; ``model`` may be wrapped in DDP. ``mid_epoch``: when written
    inside an epoch, each rank's loader position, RNG state and epoch tallies (rank order)."""
    model = getattr(model, "module", model)
    doc = {
        "format": CHECKPOINT_FORMAT,
        "config": config.to_dict(),
        "model": model.state_dict(),
        "optimizer": optimizer.state_dict(),
        "scheduler": scheduler.state_dict(),
        "epoch": epoch,
        "step": step,
        "metrics": dict(metrics or {}),
        "rng": rng_state(),
        "mid_epoch": mid_epoch,
    }
    buf = io.BytesIO()
    torch.save(doc, buf)
    atomic_write_bytes(path, buf.getvalue())


def load_checkpoint(path: str | Path, map_location: str | torch.device = "cpu") -> dict[str, Any]:
    """The checkpoint dict; a file that is not a densetnt checkpoint is a ModelError naming it."""
    try:
        doc = torch.load(path, map_location=map_location, weights_only=True)
    except FileNotFoundError:
        raise ModelError(f"{path}: no such checkpoint") from None
    except Exception as e:  # noqa: BLE001 - any unpickling failure means "not a valid checkpoint"
        raise ModelError(f"{path}: not a readable checkpoint ({e})") from None
    if not isinstance(doc, dict) or doc.get("format") != CHECKPOINT_FORMAT:
        raise ModelError(f"{path}: not a {CHECKPOINT_FORMAT} file")
    return doc


def model_from_checkpoint(doc_or_path: dict[str, Any] | str | Path) -> tuple[DenseTNT, TrainConfig]:
    """Rebuild the model from the config stored in the checkpoint alone; returns (model in eval mode, config)."""
    doc = load_checkpoint(doc_or_path) if not isinstance(doc_or_path, dict) else doc_or_path
    config = TrainConfig.from_dict(doc["config"])
    model = DenseTNT(ModelConfig.from_dict(doc["config"]["model"]))
    model.load_state_dict(doc["model"])
    return model.eval(), config
