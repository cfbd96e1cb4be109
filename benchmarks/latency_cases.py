"""The scenes the latency benchmark times: the real Waymo fixture and synthetic scenes tiled to a given map
size, each with 1 and 8 vehicle targets."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from densetnt_rt.scene import Scene
from densetnt_rt.scene.model import VALID

SIZES = ((50, 10), (200, 40), (800, 120), (3000, 250))  # (lane polylines, agents)
WAYMO_FIXTURE = "waymo/637f20cafde22ff8.tfrecord"


@dataclass(frozen=True)
class Case:
    name: str
    scene: Scene
    info: dict


def make_cases(shared: Path | None, smoke: bool = False) -> list[Case]:
    scenes = []
    if shared is not None and (shared / WAYMO_FIXTURE).is_file() and not smoke:
        from densetnt_rt.readers.waymo import read_file

        scenes.append(("waymo fixture", next(iter(read_file(shared / WAYMO_FIXTURE)))))
    from densetnt.synth import generate_scene

    base = generate_scene(300000, target_type="vehicle")
    for lanes, agents in SIZES[:1] if smoke else SIZES:
        scenes.append((f"synthetic {lanes} lanes", tiled(base, lanes, agents)))
    cases = []
    for name, scene in scenes:
        for n in (1,) if smoke else (1, 8):
            s = with_vehicle_targets(scene, n)
            cases.append(
                Case(
                    f"{name}, {len(s.targets)} target{'s' * (len(s.targets) > 1)}",
                    s,
                    {"lanes": len(s.map.lanes), "agents": len(s.tracks), "targets": len(s.targets)},
                )
            )
    return cases


def with_vehicle_targets(scene: Scene, n: int) -> Scene:
    """The scene's first target, then the vehicles valid now that are nearest to it, ``n`` in all."""
    c = scene.current_index
    first = scene.track(scene.targets[0])
    cand = [t for t in scene.tracks if t.type == "vehicle" and t.states[c, VALID] > 0.5 and t.id != first.id]
    cand.sort(key=lambda t: float(np.hypot(*(t.states[c, :2] - first.states[c, :2]))))
    return replace(scene, targets=(first.id, *[t.id for t in cand[: n - 1]]))


def tiled(base: Scene, lanes: int, agents: int) -> Scene:
    """``base`` with its map repeated on a square grid of tiles until it has about ``lanes`` lanes, and about
    ``agents`` tracks (the base's own first, then shifted copies); the targets stay in tile (0, 0)."""
    k = max(1, int(round(np.sqrt(lanes / max(len(base.map.lanes), 1)))))
    pts = np.concatenate([ln.centerline[:, :2] for ln in base.map.lanes])
    step = np.ptp(pts, axis=0) + 60.0
    tiles = [(i, j) for i in range(k) for j in range(k)]
    m = base.map
    lanes_out, lines, edges, cross, areas, ways = [], [], [], [], [], []
    for i, j in tiles:
        off, sfx = np.array([i * step[0], j * step[1]]), ("" if (i, j) == (0, 0) else f"~{i}.{j}")
        for ln in m.lanes:
            lanes_out.append(
                replace(
                    ln,
                    id=ln.id + sfx,
                    centerline=_shift(ln.centerline, off),
                    predecessors=tuple(p + sfx for p in ln.predecessors),
                    successors=tuple(p + sfx for p in ln.successors),
                    left_neighbors=tuple(p + sfx for p in ln.left_neighbors),
                    right_neighbors=tuple(p + sfx for p in ln.right_neighbors),
                )
            )
        for src, dst in ((m.road_lines, lines), (m.road_edges, edges)):
            dst += [replace(p, id=p.id + sfx, points=_shift(p.points, off)) for p in src]
        for src, dst in ((m.crosswalks, cross), (m.drivable_areas, areas), (m.driveways, ways)):
            dst += [replace(p, id=p.id + sfx, points=_shift(p.points, off)) for p in src]
    tracks = list(base.tracks)
    for i, j in tiles[1:]:
        off = np.array([i * step[0], j * step[1]])
        for t in base.tracks:
            if len(tracks) >= agents:
                break
            s = t.states.copy()
            s[:, :2] += off
            tracks.append(replace(t, id=f"{t.id}~{i}.{j}", states=s))
    keep = set(base.targets) | {base.sdc}
    tracks = [t for t in tracks if t.id in keep] + [t for t in tracks if t.id not in keep][: max(0, agents - len(keep))]
    new_map = replace(
        m,
        lanes=tuple(lanes_out),
        road_lines=tuple(lines),
        road_edges=tuple(edges),
        crosswalks=tuple(cross),
        drivable_areas=tuple(areas),
        driveways=tuple(ways),
        stop_signs=(),
    )
    return replace(base, map=new_map, tracks=tuple(tracks), signals=())


def _shift(points: np.ndarray, off: np.ndarray) -> np.ndarray:
    out = np.array(points, dtype=np.float64, copy=True)
    out[:, :2] += off
    return out
