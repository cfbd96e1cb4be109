"""Synthetic graph inputs of any size, with the padding patterns real batches have.

Each batch row b has its own number of real polylines, vectors, goals and prefix slots; padded entries hold
random garbage (never zeros) so that a graph which leaks padding into a result fails the parity check.
"""

from __future__ import annotations

from typing import Final

import numpy as np

from densetnt_export.signature import GraphSignature

EXPORT_SIZES: Final = {"B": 2, "P": 7, "V": 9, "G": 11, "M": 3, "Z": 5, "N": 6}
"""Sizes of the example inputs the graphs are traced with (all >= 2 so that no axis is specialised to 1)."""

PARITY_SIZES: Final = (
    {"B": 1, "P": 1, "V": 1, "G": 1, "M": 1, "Z": 1, "N": 1},
    {"B": 3, "P": 23, "V": 10, "G": 150, "M": 6, "Z": 6, "N": 40},
    {"B": 4, "P": 61, "V": 4, "G": 37, "M": 36, "Z": 13, "N": 17},
)
"""Sizes the parity check runs the graphs at: different from :data:`EXPORT_SIZES` on every axis."""

COORD_RANGE_M: Final = 60.0


def _prefix_mask(rows: int, length: int, rng: np.random.Generator) -> np.ndarray:
    """(rows, length) bool: row i has its first k_i >= 1 entries True; row 0 is all True (one row is full)."""
    counts = rng.integers(1, length + 1, size=rows)
    counts[0] = length
    return np.arange(length)[None, :] < counts[:, None]


def _coords(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    return rng.uniform(-COORD_RANGE_M, COORD_RANGE_M, size=shape).astype(np.float32)


def _features(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    return rng.normal(0.0, 1.0, size=shape).astype(np.float32)


def synthetic_inputs(
    sig: GraphSignature, sizes: dict[str, int], rng: np.random.Generator, stage: int = 0
) -> dict[str, np.ndarray]:
    """Inputs for graph ``sig`` at ``sizes`` (B, P, V, G, M, Z), keyed by input name, in signature order.

    ``stage`` (goal scorer only) sets the stage input and the prefix slots in use (stage s uses slots < s).
    """
    b, p, v, g = sizes["B"], sizes["P"], sizes["V"], sizes["G"]
    poly = _prefix_mask(b, p, rng)  # (B, P)
    vec = np.stack([_prefix_mask(p, v, rng) for _ in range(b)]) & poly[:, :, None]  # (B, P, V)
    out: dict[str, np.ndarray] = {}
    for spec in sig.inputs:
        shape = spec.concrete(sizes)
        if spec.name == "vectors":
            x = _features(rng, shape)
            x[..., :4] *= 20.0  # start and end points in metres
            out[spec.name] = x
        elif spec.name == "vector_mask":
            out[spec.name] = vec
        elif spec.name == "polyline_mask":
            out[spec.name] = poly
        elif spec.name == "stage":
            out[spec.name] = np.array([stage], dtype=np.int64)
        elif spec.name == "goal_mask":
            out[spec.name] = _prefix_mask(b, g, rng)
        elif spec.name == "prefix_mask":
            out[spec.name] = np.broadcast_to(np.arange(shape[-1]) < stage, shape).copy()
        elif spec.name in ("goals", "prefixes", "goal_sets"):
            out[spec.name] = _coords(rng, shape)
        elif spec.name == "element_routes":  # (B, P, R): flags, distances / 100 m, hop counts
            out[spec.name] = rng.uniform(0.0, 1.5, size=shape).astype(np.float32)
        elif spec.name in ("map_mask", "element_mask"):
            out[spec.name] = _prefix_mask(b, shape[1], rng)
        elif spec.name in ("poses", "map_poses"):  # (B, P, 4): x, y in metres, then the cos and sin of a heading
            angle = rng.uniform(-np.pi, np.pi, size=shape[:-1])
            xy = _coords(rng, (*shape[:-1], 2))
            out[spec.name] = np.concatenate([xy, np.stack([np.cos(angle), np.sin(angle)], -1)], -1).astype(np.float32)
        else:  # element_features, target_context
            out[spec.name] = _features(rng, shape)
    return out
