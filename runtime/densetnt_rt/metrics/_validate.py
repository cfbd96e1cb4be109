"""Shape checks shared by the metric functions: clear ``ValueError``s at the boundary, plain code inside."""

from __future__ import annotations

import numpy as np


def as_float(name: str, value: object, ndim: int, last: int | None = None) -> np.ndarray:
    """``value`` as a float64 array of ``ndim`` dimensions (and last axis ``last`` when given)."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != ndim or (last is not None and arr.shape[-1] != last):
        want = f"{ndim}-d" + (f" with last axis {last}" if last is not None else "")
        raise ValueError(f"{name}: expected a {want} array, got shape {arr.shape}")
    return arr


def as_bool(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a bool array of exactly ``shape``."""
    arr = np.asarray(value, dtype=bool)
    if arr.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {arr.shape}")
    return arr


def same_shape(name: str, arr: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """``arr`` itself, after checking that its shape is ``shape``."""
    if arr.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {arr.shape}")
    return arr


def batch_trajectories(pred: object, gt: object) -> tuple[np.ndarray, np.ndarray]:
    """pred (B, K, T, 2) and gt (B, T, 2) as float64, with matching B and T."""
    p = as_float("pred", pred, 4, 2)
    g = as_float("gt", gt, 3, 2)
    if p.shape[0] != g.shape[0] or p.shape[2] != g.shape[1]:
        raise ValueError(f"pred {p.shape} and gt {g.shape} disagree on batch size or steps")
    if p.shape[1] == 0:
        raise ValueError("pred: at least one mode is needed")
    return p, g


def check_step(step: int, num_steps: int) -> int:
    """``step`` as an int, after checking that it indexes ``num_steps`` future steps."""
    if not 0 <= step < num_steps:
        raise ValueError(f"measured step {step} is outside the {num_steps} predicted steps")
    return int(step)
