"""The scene lattice (goals.lattice = "scene"): every target's candidates are cells of one world-aligned grid, so
targets of a scene share cells; the lane surface stays covered whatever the target's heading; the envelope, the
free-space disk and the fallback land on the same grid; the targets of a scene share one pass over the map and get
what each would get alone; the paper's target lattice is untouched by the option."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from densetnt_rt.errors import ConfigError
from densetnt_rt.goals import GoalConfig, sample_goals
from densetnt_rt.scene import Lane, MapData, Scene
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene, target_frame
from densetnt_rt.vectorise.vectoriser import in_submap
from tests.runtime.test_vectoriser import _rigid
from tests.scenes import straight_road_scene, straight_track

SCENE = GoalConfig.for_agent_type("vehicle", lattice="scene", envelope_horizon_s=8.0)


def _world(scene: Scene, cfg: GoalConfig):
    """{target: (G, 2) float64 world positions of its candidates}, and the prepared scene."""
    prepared = prepare_scene(scene, VectoriserConfig())
    batch = sample_goals(prepared, scene.targets, cfg)
    out = {t: target_frame(prepared, t).to_world(batch.row(b).astype(np.float64)) for b, t in enumerate(scene.targets)}
    return out, prepared, batch


def _two_targets(heading_rad: float = 0.37) -> Scene:
    base = straight_road_scene(heading_rad=heading_rad, offset=(1234.3, -567.8))
    d = np.array([np.cos(heading_rad), np.sin(heading_rad)])
    turned = straight_track("3", np.array([1234.3, -567.8]) + 60.0 * d + [0.3, 1.1], 8.0 * np.array([-d[1], d[0]]))
    return replace(base, tracks=(*base.tracks, turned), targets=("1", "3"))


def test_candidates_of_every_target_are_cells_of_one_world_grid() -> None:
    scene = _two_targets()
    world, prepared, batch = _world(scene, SCENE)
    assert batch.on_lattice is not None and batch.cells is not None
    for b, t in enumerate(scene.targets):  # each target's own position, off the lattice, and nothing else
        on = batch.on_lattice[b, batch.mask[b]]
        assert (~on).sum() == 1
        np.testing.assert_allclose(world[t][~on][0], target_frame(prepared, t).origin, atol=1e-9)
        np.testing.assert_array_equal(batch.cells[b, batch.mask[b]][on], np.round(world[t][on]))
        world[t] = world[t][on]
    cells = {t: np.round(w) for t, w in world.items()}
    for t, w in world.items():
        np.testing.assert_allclose(w, cells[t], atol=2e-4)  # world multiples of 1 m (float32 local points)
        assert len(np.unique(cells[t], axis=0)) == len(w)
    a, b = ({tuple(c) for c in cells[t].astype(np.int64).tolist()} for t in ("1", "3"))
    # every lane cell of target 1 inside target 3's submap is one of target 3's cells too
    lane = scene.map.lanes[0].centerline
    d = (lane[1] - lane[0]) / np.linalg.norm(lane[1] - lane[0])
    off = np.abs((cells["1"] - lane[0]) @ np.array([-d[1], d[0]]))
    frame3 = target_frame(prepared, "3")
    in3 = in_submap(frame3.to_local(cells["1"]), prepared.config, frame3.submap_extra_m)
    on_lane = cells["1"][(off <= 2.0) & in3].astype(np.int64)
    assert len(on_lane) > 300 and {tuple(c) for c in on_lane.tolist()} <= b
    assert len(a & b) >= len(on_lane)
    assert not batch.fallback.any()


def test_only_the_target_lattice_is_aligned_with_the_target() -> None:
    scene = _two_targets()
    _, _, paper = _world(scene, replace(SCENE, lattice="target"))
    _, _, ours = _world(scene, SCENE)
    local, rotated = paper.row(0), ours.row(0)
    np.testing.assert_array_equal(local, np.round(local))  # the paper's grid: target-frame integers
    assert np.abs(rotated - np.round(rotated)).max() > 0.2  # the scene grid is turned by the heading (0.37 rad)


@pytest.mark.parametrize("heading", [np.pi / 2, 0.3, -2.0])
def test_the_lane_surface_is_covered_at_any_heading(heading: float) -> None:
    a = np.linspace(-np.pi / 2, 0.6, 80)
    lane = Lane("arc", np.stack([40 * np.cos(a) - 40, 40 * np.sin(a) + 40], 1), width_m=3.5)
    target = straight_track("t", (0.0, 0.0), (np.cos(heading), np.sin(heading)))
    scene = Scene("g", 0.1, 10, (target,), ("t",), MapData(lanes=(lane,)))
    world, prepared, _ = _world(scene, replace(SCENE, envelope_horizon_s=0.0, free_space_radius_m=0.0))
    pts = prepared.lane_points
    rng = np.random.default_rng(0)
    i = rng.integers(0, len(pts) - 1, 3000)
    c = pts[i] + rng.random(3000)[:, None] * (pts[i + 1] - pts[i])
    d = (pts[i + 1] - pts[i]) / np.linalg.norm(pts[i + 1] - pts[i], axis=1, keepdims=True)
    surface = c + np.stack([-d[:, 1], d[:, 0]], 1) * rng.uniform(-1.75, 1.75, (3000, 1))
    local = target_frame(prepared, "t").to_local(surface)
    inside = np.linalg.norm(local - [0.0, 30.0], axis=1) <= 79.0
    dist = np.sqrt(((surface[inside][:, None] - world["t"][None]) ** 2).sum(-1)).min(1)
    assert dist.max() <= 0.75


def test_envelope_disk_and_fallback_land_on_the_world_grid() -> None:
    target = straight_track("t", (10.3, 20.6), (6.0 * np.cos(0.8), 6.0 * np.sin(0.8)))
    empty = Scene("e", 0.1, 10, (target,), ("t",), MapData(lanes=()))
    world, _, batch = _world(empty, SCENE)
    assert batch.fallback.tolist() == [True]
    assert batch.on_lattice is not None and (~batch.on_lattice[0, batch.mask[0]]).sum() == 1  # its own position
    grid = world["t"][batch.on_lattice[0, batch.mask[0]]]
    np.testing.assert_allclose(grid, np.round(grid), atol=2e-4)
    assert len(np.unique(np.round(grid), axis=0)) == len(grid)
    paper, _, _ = _world(empty, replace(SCENE, lattice="target"))
    assert abs(len(world["t"]) - len(paper["t"])) < 0.1 * len(paper["t"])  # same area, another grid


def test_whole_cell_shifts_give_the_same_candidates() -> None:
    scene = _two_targets()
    moved = _rigid(scene, 0.0, (300.0, -200.0))
    _, _, a = _world(scene, SCENE)
    _, _, b = _world(moved, SCENE)
    for r in range(2):
        np.testing.assert_allclose(a.row(r), b.row(r), atol=1e-3)


@pytest.mark.parametrize("agent_type", ["vehicle", "pedestrian", "cyclist"])
def test_targets_sampled_together_get_what_each_gets_alone(agent_type: str) -> None:
    """The scene's map cells computed once (around the first target's anchor) and shifted to each target's
    lattice give the same candidates, bit for bit, as sampling that target alone; scenes with driveways or
    crosswalks."""
    from densetnt.synth import generate_scene

    cfg = GoalConfig.for_agent_type(agent_type, lattice="scene", include_crosswalks=True)
    for seed in (300001, 300004, 300007):
        scene = generate_scene(seed, target_type=agent_type)
        prepared = prepare_scene(scene, VectoriserConfig())
        assert len(scene.targets) >= 2 and (scene.map.driveways or scene.map.crosswalks)
        together = sample_goals(prepared, scene.targets, cfg)
        for b, t in enumerate(scene.targets):
            alone = sample_goals(prepared, [t], cfg)
            np.testing.assert_array_equal(together.row(b), alone.row(0))
            assert together.fallback[b] == alone.fallback[0]


def test_unknown_lattice_is_refused() -> None:
    with pytest.raises(ConfigError, match="lattice must be"):
        GoalConfig(lattice="polar")  # type: ignore[arg-type]


def test_a_target_s_own_position_joins_on_the_scene_lattice_only() -> None:
    """On the scene lattice the target's position joins off the lattice (no cell is there); the target lattice
    (the paper's) is left as it was, with or without a free-space disk holding cell (0, 0)."""
    scene = _two_targets()
    _, _, without = _world(scene, replace(SCENE, own_position=False))
    _, _, with_own = _world(scene, SCENE)
    assert without.on_lattice is not None and with_own.on_lattice is not None
    assert without.on_lattice[without.mask].all()
    for b in range(2):
        np.testing.assert_array_equal(with_own.row(b)[:-1], without.row(b))  # the same cells, then its position
        np.testing.assert_array_equal(with_own.row(b)[-1], [0.0, 0.0])
        assert not with_own.on_lattice[b, int(with_own.mask[b].sum()) - 1]
    for free_m in (3.0, 0.0):
        target = replace(SCENE, lattice="target", free_space_radius_m=free_m)
        _, _, a = _world(scene, target)
        _, _, b = _world(scene, replace(target, own_position=False))
        assert a.on_lattice is not None and a.on_lattice[a.mask].all()
        for r in range(2):
            np.testing.assert_array_equal(a.row(r), b.row(r))
    assert "own_position" not in target.to_dict() and "own_position" in SCENE.to_dict()  # old caches and readers
