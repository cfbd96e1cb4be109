"""A backend wrapper that records every graph call the decoding pipeline makes, to replay it elsewhere."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt_rt.backend import Backend

CALLS = {
    "encoder": "encode",
    "goal_scorer": "score_goals",
    "completer": "complete",
    "context_keys": "context_keys",
    "goal_context": "goal_context",
    "context_scorer": "score_context",
    "map_encoder": "encode_map",
    "agent_encoder": "encode_agents",
}
"""Graph name -> :class:`~densetnt_rt.backend.Backend` method name."""


@dataclass(frozen=True)
class GraphCall:
    """One call: graph name, its inputs (in signature order) and the outputs the recorded backend returned."""

    graph: str
    inputs: tuple[np.ndarray, ...]
    outputs: tuple[np.ndarray, ...]


class RecordingBackend:
    """Forwards to ``inner`` and appends a :class:`GraphCall` (with copies of the arrays) per call."""

    def __init__(self, inner: Backend) -> None:
        self.inner = inner
        self.calls: list[GraphCall] = []

    def _record(self, graph: str, args: tuple[np.ndarray, ...]):
        out = getattr(self.inner, CALLS[graph])(*args)
        outs = out if isinstance(out, tuple) else (out,)
        self.calls.append(GraphCall(graph, tuple(np.array(a) for a in args), tuple(np.array(o) for o in outs)))
        return out

    def encode(self, vectors, vector_mask, polyline_mask, poses):
        return self._record("encoder", (vectors, vector_mask, polyline_mask, poses))

    def score_goals(
        self,
        stage,
        goals,
        goal_mask,
        element_features,
        polyline_mask,
        target_context,
        prefixes,
        prefix_mask,
        element_routes=None,
    ):
        args = (stage, goals, goal_mask, element_features, polyline_mask, target_context, prefixes, prefix_mask)
        return self._record("goal_scorer", (*args, *(() if element_routes is None else (element_routes,))))

    def complete(self, goal_sets, element_features, polyline_mask, target_context):
        return self._record("completer", (goal_sets, element_features, polyline_mask, target_context))

    @property
    def has_shared_context(self) -> bool:
        return bool(getattr(self.inner, "has_shared_context", False))

    def context_keys(self, stage, element_features):
        return self._record("context_keys", (stage, element_features))

    def goal_context(self, stage, goals, keys, polyline_mask):
        return self._record("goal_context", (stage, goals, keys, polyline_mask))

    def score_context(
        self,
        stage,
        goals,
        goal_mask,
        context,
        target_context,
        prefixes,
        prefix_mask,
        element_features=None,
        element_mask=None,
        element_routes=None,
    ):
        args = (stage, goals, goal_mask, context, target_context, prefixes, prefix_mask)
        elements = () if element_features is None else (element_features, element_mask)
        routes = () if element_routes is None else (element_routes,)
        return self._record("context_scorer", (*args, *elements, *routes))

    @property
    def context_reads_elements(self) -> bool:
        return bool(getattr(self.inner, "context_reads_elements", False))

    @property
    def reads_routes(self) -> bool:
        return bool(getattr(self.inner, "reads_routes", False))

    @property
    def has_map_stream(self) -> bool:
        return bool(getattr(self.inner, "has_map_stream", False))

    def encode_map(self, vectors, vector_mask, polyline_mask, poses):
        return self._record("map_encoder", (vectors, vector_mask, polyline_mask, poses))

    def encode_agents(self, vectors, vector_mask, polyline_mask, poses, map_features, map_poses, map_mask):
        args = (vectors, vector_mask, polyline_mask, poses, map_features, map_poses, map_mask)
        return self._record("agent_encoder", args)


def run_call(backend: Backend, graph: str, inputs: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    """Call ``backend``'s method for ``graph`` on ``inputs``; the outputs as a tuple."""
    out = getattr(backend, CALLS[graph])(*inputs)
    return out if isinstance(out, tuple) else (out,)
