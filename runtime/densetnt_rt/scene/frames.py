"""A recorded scene replayed as a tracker's stream: the same scene at successive current steps."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from densetnt_rt.scene.model import VALID, Scene


def frames_at(scene: Scene, steps: Sequence[int], same_targets: bool = False) -> list[Scene]:
    """The scene with each of ``steps`` as its current step, all sharing ``scene.map`` (the object, so a
    :class:`~densetnt_rt.StreamingPredictor` keeps its map work); each frame's targets are those of
    ``scene.targets`` with a valid state at its step, or (``same_targets``) those valid at every step, in every
    frame. Steps outside ``0 .. scene.num_steps - 1`` are an error."""
    bad = [c for c in steps if not 0 <= c < scene.num_steps]
    if bad:
        raise ValueError(f"steps {bad} outside the scene's 0 .. {scene.num_steps - 1}")

    def valid(tid: str, c: int) -> bool:
        return bool(scene.track(tid).states[c, VALID] > 0.5)

    if same_targets:
        every = tuple(t for t in scene.targets if all(valid(t, c) for c in steps))
        return [replace(scene, current_index=c, targets=every) for c in steps]
    return [replace(scene, current_index=c, targets=tuple(t for t in scene.targets if valid(t, c))) for c in steps]
