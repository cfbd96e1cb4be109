"""The model's own configuration: stored in every checkpoint (and by the exporter in ``model.json``)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from densetnt_rt.backend import DEFAULT_HORIZONS_S, NUM_SLOTS, NUM_STAGES
from densetnt_rt.errors import ConfigError
from densetnt_rt.vectorise import features as F

CONTEXT_POSE_TERMS = ("cos", "sin", "u", "w", "px", "py", "r2", "x_m", "y_m")
"""An element's pose terms in its shared-goal-context keys, after the key numbers and the value features."""


@dataclass(frozen=True)
class ModelConfig:
    """Sizes of the DenseTNT network.

    hidden_size: H everywhere. subgraph_depth blocks of subgraph_heads-head self-attention over the vectors of
    a polyline; global_heads-head attention over polylines per branch; goal_heads-head goal-to-map attention.
    horizons_s: the three auto-regressive goal horizons (s); future_steps: T trajectory steps of dt_s seconds,
    step 0 is one dt after the current step, so horizon h is step round(h / dt_s) - 1.
    coord_scale: metres are multiplied by it before entering a network (keeps LayerNorm inputs O(1)).
    encoder: "target" (the paper: polylines in the target frame, one encoder pass per target) or "scene"
    (polylines in their own frames, a relative-pose global graph, so one encoder pass serves every target of a
    scene; the goal-to-map attention then reads each element's pose in the target frame). global_radius_m and
    goal_radius_m (scene encoder only): keys farther than this are not attended to (0: every key).
    goal_context: "target" (the paper: the goal scorer's goal-to-map attention asks from the goal's position in
    the target frame) or "shared" (scene encoder only: a goal cell's map context no target enters,
    :mod:`densetnt.model.goal_context`, so targets sharing a cell can share it; the completer keeps the paper's).
    goal_bump (shared context only): how an element's squared-distance weight d comes from its key projection x,
    "softplus" (d = softplus(x), starting at 10: Adam moves x by about the learning rate per step, so the bump's
    width hardly leaves its 10 m start) or "log" (d = exp(x): a step moves the width by a factor).
    map_context (shared context only): "joint" (the paper: every polyline attends to every other, map and agents,
    and a goal cell's context reads every element) or "map" (map polylines attend to map polylines only and a
    goal cell's context reads map elements only, so both depend on the map alone and a stream of frames of one
    map can keep them; agents still attend to everything).
    goal_target: "add" (the target's context enters the scorer's hidden layer as one per-target bias) or "mlp"
    (also a hidden layer of its own over [goal feature, target context] per candidate, its output weights starting
    at zero so that warm-started weights start where they were: a goal's score can then depend on the target's
    state in more than one shift per hidden unit, where the shared goal context reads no target at all).
    goal_route (shared context only): "none" or "element": the target also scores every map element of its
    submap, from the element's scene feature, its pose in the target frame and the target's context, as the
    place its goal at that horizon lies near (a softmax over the elements, trained against the elements near the
    true goal); a candidate reads that distribution smoothed around itself (:mod:`densetnt.model.route`), so a
    far cell learns whether the target heads for its road at all, which a 12 m cell context and a 50 m target
    context cannot see (docs/decisions.md, "The scene model's far misses"). "lane": the same, with each
    element's relation to the target's lane over the lane graph among the route's inputs (reachable, distance
    along the route, lanes entered, lane change: :mod:`densetnt_rt.vectorise.lane_route`; needs
    ``vectoriser.lane_route``).
    """

    hidden_size: int = 128
    num_features: int = F.NUM_FEATURES
    subgraph_depth: int = 3
    subgraph_heads: int = 2
    global_heads: int = 1
    goal_heads: int = 1
    future_steps: int = 80
    dt_s: float = 0.1
    horizons_s: tuple[float, ...] = DEFAULT_HORIZONS_S
    coord_scale: float = 0.1
    encoder: str = "target"
    global_radius_m: float = 0.0
    goal_radius_m: float = 0.0
    goal_context: str = "target"
    goal_bump: str = "softplus"
    map_context: str = "joint"
    goal_target: str = "add"
    goal_route: str = "none"

    def __post_init__(self) -> None:
        object.__setattr__(self, "horizons_s", tuple(float(h) for h in self.horizons_s))
        if len(self.horizons_s) != NUM_STAGES:
            raise ConfigError(f"model: horizons_s needs {NUM_STAGES} values, got {len(self.horizons_s)}")
        steps = self.horizon_steps
        if any(b <= a for a, b in zip(steps, steps[1:])) or steps[0] < 0:
            raise ConfigError(f"model: horizons_s must increase and be >= dt_s, got {self.horizons_s}")
        if steps[-1] >= self.future_steps:
            raise ConfigError(f"model: horizon {self.horizons_s[-1]} s is past future_steps * dt_s")
        for name in ("hidden_size", "subgraph_depth", "future_steps"):
            if getattr(self, name) < 1:
                raise ConfigError(f"model: {name} must be >= 1")
        for name in ("subgraph_heads", "global_heads", "goal_heads"):
            heads = getattr(self, name)
            if heads < 1 or self.hidden_size % heads:
                raise ConfigError(f"model: {name}={heads} must divide hidden_size={self.hidden_size}")
        if self.encoder not in ("target", "scene"):
            raise ConfigError(f"model: encoder must be 'target' or 'scene', got {self.encoder!r}")
        if self.global_radius_m < 0 or self.goal_radius_m < 0:
            raise ConfigError("model: global_radius_m and goal_radius_m must be >= 0")
        if self.encoder == "target" and (self.global_radius_m or self.goal_radius_m):
            raise ConfigError("model: global_radius_m and goal_radius_m belong to encoder=scene")
        if self.goal_context not in ("target", "shared"):
            raise ConfigError(f"model: goal_context must be 'target' or 'shared', got {self.goal_context!r}")
        if self.goal_context == "shared" and (self.encoder != "scene" or self.goal_radius_m <= 0):
            raise ConfigError("model: goal_context=shared needs encoder=scene (relative poses) and goal_radius_m > 0")
        if self.goal_bump not in ("softplus", "log"):
            raise ConfigError(f"model: goal_bump must be 'softplus' or 'log', got {self.goal_bump!r}")
        if self.goal_bump != "softplus" and self.goal_context != "shared":
            raise ConfigError("model: goal_bump belongs to goal_context=shared")
        if self.map_context not in ("joint", "map"):
            raise ConfigError(f"model: map_context must be 'joint' or 'map', got {self.map_context!r}")
        if self.map_context != "joint" and self.goal_context != "shared":
            raise ConfigError("model: map_context=map belongs to goal_context=shared")
        if self.goal_target not in ("add", "mlp"):
            raise ConfigError(f"model: goal_target must be 'add' or 'mlp', got {self.goal_target!r}")
        if self.goal_route not in ("none", "element", "lane"):
            raise ConfigError(f"model: goal_route must be 'none', 'element' or 'lane', got {self.goal_route!r}")
        if self.goal_route != "none" and self.goal_context != "shared":
            raise ConfigError(f"model: goal_route={self.goal_route} belongs to goal_context=shared")
        if self.dt_s <= 0 or self.coord_scale <= 0:
            raise ConfigError("model: dt_s and coord_scale must be positive")

    @property
    def horizon_steps(self) -> tuple[int, ...]:
        """Index into the T future steps of each horizon (29, 49, 79 for 3/5/8 s at 10 Hz)."""
        return tuple(int(round(h / self.dt_s)) - 1 for h in self.horizons_s)

    @property
    def element_size(self) -> int:
        """E: columns of an element feature the scorer and completer read (H, plus the pose for "scene")."""
        return self.hidden_size + (4 if self.encoder == "scene" else 0)

    @property
    def context_key_size(self) -> int:
        """K: columns of an element's shared-goal-context keys (``goal_context: shared``): per head a content
        logit and three geometry weights, the value features, then CONTEXT_POSE_TERMS."""
        return 4 * self.goal_heads + self.hidden_size + len(CONTEXT_POSE_TERMS)

    @property
    def num_stages(self) -> int:
        return NUM_STAGES

    @property
    def num_slots(self) -> int:
        return NUM_SLOTS

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["horizons_s"] = list(self.horizons_s)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ModelConfig:
        unknown = set(d) - {f.name for f in fields(cls)}
        if unknown:
            raise ConfigError(f"model: unknown keys {sorted(unknown)}")
        return cls(**d)
