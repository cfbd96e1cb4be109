"""The graph calls the pipeline makes (three; six for a model with the shared goal context). onnxruntime runs
them in deployment; the training package implements the same calls with eager torch modules (the "torch
backend") for evaluation and benchmarks.

Shapes: B targets, P polylines, V vectors, F features, S = 3 stages (3 s, 5 s, 8 s branches), H hidden,
G goal candidates, M prefixes, C = 2 conditioning slots, Z goal sets, T future steps. All float arrays are
float32, masks bool, ``stage`` is an int64 array of shape (1,) holding 0, 1 or 2.

encode(vectors (B, P, V, F), vector_mask (B, P, V), polyline_mask (B, P), poses (B, P, 4))
    -> element_features (B, S, P, E), target_context (B, S, H)
    Sub-graph shared by the branches, then one global interaction graph per branch. Padding never changes a
    result. target_context[:, s] is branch s's feature of polyline 0 (the target). A target-frame model (the
    paper's; vectors in the target frame) has E = H and ignores the poses; a scene model (vectors in polyline
    frames, ``model.encoder: scene``) attends with relative poses only, and its E = H + 4 columns are the
    frame-free feature followed by the element's pose (x, y, cos, sin) as given.

score_goals(stage (1,), goals (B, G, 2), goal_mask (B, G), element_features (B, P, E) of that branch,
            polyline_mask (B, P), target_context (B, H) of that branch,
            prefixes (B, M, C, 2), prefix_mask (B, M, C) [, element_routes (B, P, R)])
    -> log_probs (B, M, G): log-softmax over the G real candidates (padded ones get a large negative).
    Stage 0 uses M = 1 with an all-False prefix_mask; stage 1 conditions on slot 0 (the 3 s goal); stage 2 on
    slots 0 and 1 (3 s and 5 s goals). The goal features and goal-to-map attention are computed once per call
    and shared by all M prefixes.

A model with the shared goal context (``model.goal_context: shared``) has three calls more, the scorer split so
a scene's targets can share the first two (:class:`SharedContext`):

context_keys(stage (1,), element_features (B, P, E) of that branch)
    -> keys (B, P, K): what each element gives a goal's context, from its own feature and pose alone.
goal_context(stage (1,), goals (B, G, 2), keys (B, P, K), polyline_mask (B, P))
    -> context (B, G, H): the goals' map context, no target in it; goals and element poses in any one frame.
score_context(stage (1,), goals (B, G, 2) in the target frame, goal_mask (B, G), context (B, G, H),
              target_context (B, H), prefixes (B, M, C, 2), prefix_mask (B, M, C)
              [, element_features (B, P, E), element_mask (B, P): a goal_route model's target elements]
              [, element_routes (B, P, R)])
    -> log_probs (B, M, G), equal to score_goals on the same goals.
A ``goal_route: lane`` model's scorers also read element_routes (B, P, R), the elements' lane route features
(:mod:`densetnt_rt.vectorise.lane_route`); such a backend says so with ``reads_routes``.

A ``map_context: map`` model (map polylines see the map alone) has two calls more, the encoder split so that a
stream of frames of one map can keep the map's part (:class:`MapStream`):
encode_map(vectors (B, P, V, F), vector_mask (B, P, V), polyline_mask (B, P), poses (B, P, 4)) of map polylines
    -> map_features (B, P, H) (their sub-graph features), element_features (B, S, P, E): the map rows of encode.
encode_agents(vectors (B, A, V, F), vector_mask (B, A, V), polyline_mask (B, A), poses (B, A, 4) of agents,
              map_features (B, N, H), map_poses (B, N, 4), map_mask (B, N))
    -> element_features (B, S, A, E), target_context (B, S, H): the agent rows of encode on [agents, map].
complete(goal_sets (B, Z, S, 2), element_features (B, S, P, E), polyline_mask (B, P), target_context (B, S, H))
    -> trajectories (B, Z, T, 2) in the target frame, T future steps at the scene's dt starting one step after
    the current one.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

NUM_STAGES = 3
NUM_SLOTS = 2
DEFAULT_HORIZONS_S = (3.0, 5.0, 8.0)  # the goal horizons of the three stages (s), unless a model says otherwise
PADDED_LOG_PROB = -1.0e9  # the log-probability score_goals gives padded candidates


class Backend(Protocol):
    def encode(
        self, vectors: np.ndarray, vector_mask: np.ndarray, polyline_mask: np.ndarray, poses: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]: ...

    def score_goals(
        self,
        stage: np.ndarray,
        goals: np.ndarray,
        goal_mask: np.ndarray,
        element_features: np.ndarray,
        polyline_mask: np.ndarray,
        target_context: np.ndarray,
        prefixes: np.ndarray,
        prefix_mask: np.ndarray,
        element_routes: np.ndarray | None = None,
    ) -> np.ndarray: ...

    def complete(
        self,
        goal_sets: np.ndarray,
        element_features: np.ndarray,
        polyline_mask: np.ndarray,
        target_context: np.ndarray,
    ) -> np.ndarray: ...


class SharedContext(Protocol):
    """The three more calls of a shared-goal-context model (see the module docstring); a backend that has them says
    so with ``has_shared_context`` (:func:`shares_context`)."""

    has_shared_context: bool

    def context_keys(self, stage: np.ndarray, element_features: np.ndarray) -> np.ndarray: ...

    def goal_context(
        self, stage: np.ndarray, goals: np.ndarray, keys: np.ndarray, polyline_mask: np.ndarray
    ) -> np.ndarray: ...

    def score_context(
        self,
        stage: np.ndarray,
        goals: np.ndarray,
        goal_mask: np.ndarray,
        context: np.ndarray,
        target_context: np.ndarray,
        prefixes: np.ndarray,
        prefix_mask: np.ndarray,
        element_features: np.ndarray | None = None,
        element_mask: np.ndarray | None = None,
        element_routes: np.ndarray | None = None,
    ) -> np.ndarray: ...

    @property
    def context_reads_elements(self) -> bool:
        """Whether score_context reads the target's element_features (B, P, E) of that branch and its map
        element_mask (B, P) (a ``goal_route`` model: docs/decisions.md)."""
        ...


class MapStream(Protocol):
    """The two more calls of a ``map_context: map`` model (the module docstring); ``has_map_stream`` says so."""

    has_map_stream: bool

    def encode_map(
        self, vectors: np.ndarray, vector_mask: np.ndarray, polyline_mask: np.ndarray, poses: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]: ...

    def encode_agents(
        self,
        vectors: np.ndarray,
        vector_mask: np.ndarray,
        polyline_mask: np.ndarray,
        poses: np.ndarray,
        map_features: np.ndarray,
        map_poses: np.ndarray,
        map_mask: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]: ...


def streams_map(backend: object) -> bool:
    """Whether ``backend`` runs a ``map_context: map`` model's two encoder halves."""
    return bool(getattr(backend, "has_map_stream", False))


def shares_context(backend: object) -> bool:
    """Whether ``backend`` runs a shared-goal-context model's three extra calls."""
    return bool(getattr(backend, "has_shared_context", False))
