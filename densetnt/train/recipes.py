"""The CPU-scaled training recipe shared by the default pack (scripts/train_pack.py) and the learning benchmark
(benchmarks/learning.py), as ``densetnt train --set`` overrides on top of the paper's recipe.

It keeps the paper's optimiser (Adam, lr 1e-3 x 0.3) and shrinks the model (hidden 64, sub-graph depth 2) and
the candidates scored per training target (1024, a sampled softmax; deployment scores all of them) so that a
model trains in minutes on 2 cores. ``SCENE_ENCODER`` switches it to the scene-shared encoder
(``model.encoder=scene``: one encoder pass serves every target of a scene) instead of the paper's target-frame one;
``SHARED_GOAL_CONTEXT`` adds the target-independent goal context on the scene lattice (goal radius 12 m) and map
encodings of the map alone (``model.map_context=map``). The batch (32) and learning-rate step (every 3 epochs)
are CLI options."""

from __future__ import annotations

CPU_RECIPE: tuple[str, ...] = (
    "model.hidden_size=64",
    "model.subgraph_depth=2",
    "data.train_max_goals=1024",
    "micro_batch_size=16",
    "data.num_workers=0",  # DataLoader workers would take the 2 cores from the training threads
    "max_val_scenes=16",
    "optim.lr_step_epochs=3",
)
# polylines in their own frames and relative-pose attention in the global graph within 50 m: what both scene
# recipes share
_SCENE_FRAMES: tuple[str, ...] = (
    "model.encoder=scene",
    "data.vectoriser.frame=polyline",
    "model.global_radius_m=50",
)
# the scene-shared encoder (docs/real-roads.md, section 9) with relative goal-to-map attention within 25 m; not the
# pack's (behind it on the synthetic split so far)
SCENE_ENCODER: tuple[str, ...] = (*_SCENE_FRAMES, "model.goal_radius_m=25")
# the scene encoder with the shared goal context (docs/decisions.md, "Pricing the next architecture"): a goal
# cell's map context no target enters, on one world-aligned goal lattice, so a scene's targets can share it; its
# goal radius 12 m, not 25 (docs/decisions.md, "A 12 m goal radius for the shared context": half the pairs, the
# epoch-4 weights about even on the real sets without retraining); map polylines and goal cells that see the map
# alone, so a stream keeps them across frames (docs/decisions.md, "Map polylines that see the map alone")
SHARED_GOAL_CONTEXT: tuple[str, ...] = (
    *_SCENE_FRAMES,
    "model.goal_radius_m=12",
    "model.goal_context=shared",
    "data.goals.lattice=scene",
    "model.map_context=map",
)
CPU_BATCH_SIZE = 32


def recipe_args(extra: tuple[str, ...] | list[str] = ()) -> list[str]:
    """``["--batch-size", "32", "--set", "model.hidden_size=64", ...]`` for ``densetnt train``."""
    sets = [a for s in (*CPU_RECIPE, *extra) for a in ("--set", s)]
    return ["--batch-size", str(CPU_BATCH_SIZE), *sets]
