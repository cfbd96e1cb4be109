"""Vectorised summary of scene files: what the model would see for each target, and how long it took."""

from __future__ import annotations

import time
from dataclasses import dataclass

from densetnt_rt.goals import GoalConfig, sample_goals
from densetnt_rt.scene import Scene
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene, vectorise_targets


@dataclass(frozen=True)
class TargetSummary:
    scenario_id: str
    track_id: str
    agent_type: str
    agents: int
    map_segments: int
    vectors: int
    goals: int
    fallback: bool


def summarise_scene(scene: Scene, config: VectoriserConfig) -> tuple[list[TargetSummary], float]:
    """Vectorise every target and sample its goals; returns the per-target summary and the time in ms."""
    start = time.perf_counter()
    prepared = prepare_scene(scene, config)
    batch = vectorise_targets(prepared, scene.targets)
    out = []
    for b, tid in enumerate(scene.targets):
        track = scene.track(tid)
        goals = sample_goals(prepared, [tid], GoalConfig.for_agent_type(track.type))
        n_poly = int(batch.polyline_mask[b].sum())
        out.append(
            TargetSummary(
                scenario_id=scene.scenario_id,
                track_id=tid,
                agent_type=track.type,
                agents=int(batch.num_agents[b]),
                map_segments=n_poly - int(batch.num_agents[b]),
                vectors=int(batch.vector_mask[b].sum()),
                goals=int(goals.mask.sum()),
                fallback=bool(goals.fallback[0]),
            )
        )
    return out, (time.perf_counter() - start) * 1e3
