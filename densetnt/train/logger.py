"""Run logs: JSON lines (``log.jsonl``), optional TensorBoard, and the loss-curve PNG drawn at the end."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any


class RunLogger:
    """Appends one JSON object per event to ``<out_dir>/log.jsonl``; mirrors scalars to TensorBoard when asked
    and importable (a missing tensorboard prints one warning and is otherwise ignored)."""

    def __init__(self, out_dir: str | Path, tensorboard: bool = False, fresh: bool = True) -> None:
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.out_dir / "log.jsonl"
        if fresh and self.path.exists():
            self.path.unlink()
        self._tb = _tensorboard(self.out_dir / "tb") if tensorboard else None

    def log(self, event: str, step: int, **values: Any) -> None:
        record = {"event": event, "step": step, **{k: _clean(v) for k, v in values.items()}}
        with open(self.path, "a", encoding="utf-8") as f:
            f.write(json.dumps(record) + "\n")
        if self._tb is not None:
            for k, v in values.items():
                if isinstance(v, (int, float)) and not isinstance(v, bool):
                    self._tb.add_scalar(f"{event}/{k}", v, step)

    def close(self) -> None:
        if self._tb is not None:
            self._tb.close()


def _clean(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _tensorboard(log_dir: Path):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        print("warning: tensorboard is not installed; logging to log.jsonl only", file=sys.stderr)
        return None
    return SummaryWriter(str(log_dir))


def read_log(path: str | Path) -> list[dict[str, Any]]:
    """The records of a log.jsonl; on a resumed run a repeated step keeps its last record."""
    records: dict[tuple[str, int], dict[str, Any]] = {}
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if line.strip():
            r = json.loads(line)
            records[(r["event"], r["step"])] = r
    return sorted(records.values(), key=lambda r: (r["step"], r["event"]))


def plot_loss_curve(log_path: str | Path, png_path: str | Path) -> None:
    """Training loss per logged step and validation loss per epoch, on a log scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    records = read_log(log_path)
    train = [(r["step"], r["loss"]) for r in records if r["event"] == "train" and r.get("loss")]
    val = [(r["step"], r["val_loss"]) for r in records if r["event"] == "epoch" and r.get("val_loss")]
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    if train:
        ax.plot(*zip(*train), label="train loss", lw=1.2)
    if val:
        ax.plot(*zip(*val), "o-", label="validation loss", lw=1.5)
    ax.set_xlabel("step")
    ax.set_ylabel("loss")
    if train or val:
        ax.set_yscale("log")
        ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(png_path)
    plt.close(fig)
