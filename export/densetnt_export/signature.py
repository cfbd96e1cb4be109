"""The exact input/output signature of the three exported graphs, taken from :mod:`densetnt_rt.backend`.

One table drives everything that must agree: the wrappers' argument order, the exporter's names and dynamic
axes, the synthetic parity inputs and the ``inputs``/``outputs`` entries of ``model.json``. A dimension is an
int (fixed by the model config) or one of the symbolic names B, P, V, G, M, Z (dynamic axes).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

from densetnt.model.config import ModelConfig
from densetnt_rt.backend import NUM_SLOTS, NUM_STAGES
from densetnt_rt.vectorise.lane_route import NUM_ROUTE_FEATURES

DYNAMIC_DIMS: Final = ("B", "P", "V", "G", "M", "Z")
Dim = int | str


@dataclass(frozen=True)
class TensorSpec:
    """One graph input or output: name, dtype ("float32", "bool" or "int64") and shape."""

    name: str
    dtype: str
    shape: tuple[Dim, ...]

    def to_dict(self) -> dict[str, object]:
        return {"name": self.name, "dtype": self.dtype, "shape": list(self.shape)}

    def concrete(self, sizes: dict[str, int]) -> tuple[int, ...]:
        """The shape with every symbolic dimension replaced by ``sizes[name]``."""
        return tuple(sizes[d] if isinstance(d, str) else d for d in self.shape)


@dataclass(frozen=True)
class GraphSignature:
    name: str
    inputs: tuple[TensorSpec, ...]
    outputs: tuple[TensorSpec, ...]

    @property
    def input_names(self) -> list[str]:
        return [t.name for t in self.inputs]

    @property
    def output_names(self) -> list[str]:
        return [t.name for t in self.outputs]

    @property
    def dynamic_dims(self) -> tuple[str, ...]:
        """Symbolic dimensions of the inputs, in first-use order."""
        seen: list[str] = []
        for t in self.inputs:
            seen += [d for d in t.shape if isinstance(d, str) and d not in seen]
        return tuple(seen)


def graph_signatures(config: ModelConfig) -> dict[str, GraphSignature]:
    """The signature of the encoder, goal scorer and completer (the keys, in the order of
    :data:`densetnt_rt.model.manifest.GRAPHS`) for a model of ``config``; with the shared goal context also of
    its three split graphs (:data:`~densetnt_rt.model.manifest.SHARED_GRAPHS`)."""
    s, c, h, f, t = NUM_STAGES, NUM_SLOTS, config.hidden_size, config.num_features, config.future_steps
    e = config.element_size
    ts = TensorSpec
    poses = (ts("poses", "float32", ("B", "P", 4)),) if config.encoder == "scene" else ()  # read by "scene" only
    lanes = (ts("element_routes", "float32", ("B", "P", NUM_ROUTE_FEATURES)),) if config.goal_route == "lane" else ()
    sigs = {
        "encoder": GraphSignature(
            "encoder",
            (
                ts("vectors", "float32", ("B", "P", "V", f)),
                ts("vector_mask", "bool", ("B", "P", "V")),
                ts("polyline_mask", "bool", ("B", "P")),
                *poses,
            ),
            (ts("element_features", "float32", ("B", s, "P", e)), ts("target_context", "float32", ("B", s, h))),
        ),
        "goal_scorer": GraphSignature(
            "goal_scorer",
            (
                ts("stage", "int64", (1,)),
                ts("goals", "float32", ("B", "G", 2)),
                ts("goal_mask", "bool", ("B", "G")),
                ts("element_features", "float32", ("B", "P", e)),
                ts("polyline_mask", "bool", ("B", "P")),
                ts("target_context", "float32", ("B", h)),
                ts("prefixes", "float32", ("B", "M", c, 2)),
                ts("prefix_mask", "bool", ("B", "M", c)),
                *lanes,
            ),
            (ts("log_probs", "float32", ("B", "M", "G")),),
        ),
        "completer": GraphSignature(
            "completer",
            (
                ts("goal_sets", "float32", ("B", "Z", s, 2)),
                ts("element_features", "float32", ("B", s, "P", e)),
                ts("polyline_mask", "bool", ("B", "P")),
                ts("target_context", "float32", ("B", s, h)),
            ),
            (ts("trajectories", "float32", ("B", "Z", t, 2)),),
        ),
    }
    if config.goal_context == "shared":
        k = config.context_key_size
        route = (
            (ts("element_features", "float32", ("B", "P", e)), ts("element_mask", "bool", ("B", "P")), *lanes)
            if config.goal_route != "none"
            else ()
        )
        sigs["context_keys"] = GraphSignature(
            "context_keys",
            (ts("stage", "int64", (1,)), ts("element_features", "float32", ("B", "P", e))),
            (ts("keys", "float32", ("B", "P", k)),),
        )
        sigs["goal_context"] = GraphSignature(
            "goal_context",
            (
                ts("stage", "int64", (1,)),
                ts("goals", "float32", ("B", "G", 2)),
                ts("keys", "float32", ("B", "P", k)),
                ts("polyline_mask", "bool", ("B", "P")),
            ),
            (ts("context", "float32", ("B", "G", h)),),
        )
        sigs["context_scorer"] = GraphSignature(
            "context_scorer",
            (
                ts("stage", "int64", (1,)),
                ts("goals", "float32", ("B", "G", 2)),
                ts("goal_mask", "bool", ("B", "G")),
                ts("context", "float32", ("B", "G", h)),
                ts("target_context", "float32", ("B", h)),
                ts("prefixes", "float32", ("B", "M", c, 2)),
                ts("prefix_mask", "bool", ("B", "M", c)),
                *route,
            ),
            (ts("log_probs", "float32", ("B", "M", "G")),),
        )
    if config.map_context == "map":
        sigs |= _stream_signatures(config)
    return sigs


def _stream_signatures(config: ModelConfig) -> dict[str, GraphSignature]:
    """A ``map_context: map`` model's map and agents encoded apart (P: the map's polylines in ``map_encoder``, the
    agents' in ``agent_encoder``; N: the map's there)."""
    s, f, h, e, ts = NUM_STAGES, config.num_features, config.hidden_size, config.element_size, TensorSpec
    rows = (
        ts("vectors", "float32", ("B", "P", "V", f)),
        ts("vector_mask", "bool", ("B", "P", "V")),
        ts("polyline_mask", "bool", ("B", "P")),
        ts("poses", "float32", ("B", "P", 4)),
    )
    return {
        "map_encoder": GraphSignature(
            "map_encoder",
            rows,
            (ts("map_features", "float32", ("B", "P", h)), ts("element_features", "float32", ("B", s, "P", e))),
        ),
        "agent_encoder": GraphSignature(
            "agent_encoder",
            (
                *rows,
                ts("map_features", "float32", ("B", "N", h)),
                ts("map_poses", "float32", ("B", "N", 4)),
                ts("map_mask", "bool", ("B", "N")),
            ),
            (ts("element_features", "float32", ("B", s, "P", e)), ts("target_context", "float32", ("B", s, h))),
        ),
    }
