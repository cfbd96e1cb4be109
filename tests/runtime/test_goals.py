"""Goal sampler: coverage of the lane surface, dedup, submap clipping, sparse anchors, pedestrians, fallback."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from densetnt_rt.goals import GoalConfig, sample_goals
from densetnt_rt.goals.grid import grid_in_polygon
from densetnt_rt.scene import Lane, MapData, Polygon, Scene
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene
from tests.scenes import straight_road_scene, straight_track


def _arc_lane(radius_m=40.0, width_m=3.5) -> Lane:
    a = np.linspace(-np.pi / 2, 0.6, 80)
    pts = np.stack([radius_m * np.cos(a) - radius_m, radius_m * np.sin(a) + radius_m], 1)
    return Lane("arc", pts, width_m=width_m)


def _scene(lanes, heading=np.pi / 2, **map_kw) -> Scene:
    target = straight_track("t", (0.0, 0.0), (np.cos(heading), np.sin(heading)))
    return Scene("g", 0.1, 10, (target,), ("t",), MapData(lanes=tuple(lanes), **map_kw))


def _goals(scene, cfg=GoalConfig()):
    prepared = prepare_scene(scene, VectoriserConfig())
    return sample_goals(prepared, scene.targets, cfg), prepared


@pytest.mark.parametrize("heading", [np.pi / 2, 0.3, -2.0])
def test_every_point_of_the_lane_surface_is_near_a_candidate(heading):
    lane = _arc_lane()
    scene = _scene([lane], heading=heading)
    batch, prepared = _goals(scene)
    goals = batch.row(0).astype(np.float64)
    frame_pts = prepared.lane_points  # world, dense along the lane
    rng = np.random.default_rng(0)
    # random surface points: along the centreline, offset across up to half the width
    i = rng.integers(0, len(frame_pts) - 1, 4000)
    a, b = frame_pts[i], frame_pts[i + 1]
    t = rng.random(4000)[:, None]
    c = a + t * (b - a)
    d = (b - a) / np.linalg.norm(b - a, axis=1, keepdims=True)
    normal = np.stack([-d[:, 1], d[:, 0]], 1)
    surface = c + normal * rng.uniform(-lane.width_m / 2, lane.width_m / 2, (4000, 1))
    from densetnt_rt.vectorise import target_frame

    local = target_frame(prepared, "t").to_local(surface)
    inside = np.linalg.norm(local - [0.0, 30.0], axis=1) <= 80.0 - 1.0
    dist = np.sqrt(((local[inside][:, None] - goals[None]) ** 2).sum(-1)).min(1)
    assert dist.max() <= 0.75


def test_candidates_are_unique_grid_points_inside_the_submap():
    scene = straight_road_scene()
    batch, _ = _goals(scene)
    g = batch.row(0)
    assert len(np.unique(g, axis=0)) == len(g)
    np.testing.assert_array_equal(g, np.round(g))
    assert (np.linalg.norm(g - [0.0, 30.0], axis=1) <= 80.0).all()
    # straight 4 m lane along local +y: x in -2..2 (half width 2 + 0.71 margin), y in -50..110
    assert set(np.unique(g[:, 0]).tolist()) == {-2.0, -1.0, 0.0, 1.0, 2.0}
    assert g[:, 1].min() == -50.0 and g[:, 1].max() == 110.0
    assert len(g) == 797  # 161 rows of 5, minus the rows the circle clips near y = -50 and y = 110


def test_two_lanes_overlap_without_duplicates_and_two_goals_fit_one_lane():
    l1 = Lane("a", np.array([[0.0, -10.0], [0.0, 50.0]]), width_m=3.6)
    l2 = Lane("b", np.array([[3.6, -10.0], [3.6, 50.0]]), width_m=3.6)
    batch, _ = _goals(_scene([l1, l2]))
    g = batch.row(0)
    assert len(np.unique(g, axis=0)) == len(g)
    row = g[g[:, 1] == 20.0][:, 0]
    assert row.tolist() == [-2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]


def test_sparse_mode_puts_anchors_on_centrelines_every_few_metres():
    scene = straight_road_scene()
    batch, _ = _goals(scene, GoalConfig(mode="sparse", sparse_spacing_m=3.0))
    g = batch.row(0)
    np.testing.assert_allclose(g[:, 0], 0.0, atol=1e-4)
    gaps = np.diff(np.sort(g[:, 1]))
    np.testing.assert_allclose(gaps, 3.0, atol=1e-3)


def test_pedestrians_get_crosswalks_and_free_space():
    lane = Lane("a", np.array([[20.0, -50.0], [20.0, 100.0]]), width_m=3.0)
    cw = Polygon("cw", np.array([[10.0, 40.0], [30.0, 40.0], [30.0, 44.0], [10.0, 44.0]]))
    ped = straight_track("p", (0.0, -1.2), (0.0, 1.2), agent_type="pedestrian", length_m=0.5, width_m=0.5)
    scene = Scene("ped", 0.1, 10, (ped,), ("p",), MapData(lanes=(lane,), crosswalks=(cw,)))
    veh, _ = _goals(scene, GoalConfig.for_agent_type("vehicle"))
    peds, _ = _goals(scene, GoalConfig.for_agent_type("pedestrian"))
    gv, gp = veh.row(0), peds.row(0)
    # the vehicle's 3 m stopping disk, nothing else near it (the lane is 20 m away)
    assert (np.linalg.norm(gv, axis=1) <= 15.0).sum() == len(grid_disk_expected(3.0))
    assert not ((np.linalg.norm(gv, axis=1) > 3.0) & (np.linalg.norm(gv, axis=1) <= 15.0)).any()
    assert (np.linalg.norm(gp, axis=1) <= 15.0).sum() == len(grid_disk_expected(15.0))
    on_cw = (gp[:, 0] > 10.5) & (gp[:, 0] < 17.0) & (gp[:, 1] > 40.5) & (gp[:, 1] < 43.5)
    assert on_cw.sum() == 6 * 3  # x 11..16, y 41..43


def grid_disk_expected(r: float) -> np.ndarray:
    x, y = np.meshgrid(np.arange(-20, 21), np.arange(-20, 21))
    return np.flatnonzero(x.ravel() ** 2 + y.ravel() ** 2 <= r * r)


def test_driveway_polygon_cells():
    square = np.array([[0.2, 0.2], [3.8, 0.2], [3.8, 2.8], [0.2, 2.8]])
    cells = grid_in_polygon(square, 1.0)
    assert sorted(map(tuple, cells.tolist())) == [(x, y) for x in (1, 2, 3) for y in (1, 2)]


def test_no_lane_falls_back_to_the_constant_velocity_path():
    scene = _scene([])
    batch, _ = _goals(scene)
    assert batch.fallback.tolist() == [True]
    g = batch.row(0)
    # heading +y at 1 m/s: the 8 s path is the segment (0,0)-(0,8); every candidate within 15 m of it
    d = np.where(
        g[:, 1] < 0,
        np.linalg.norm(g, axis=1),
        np.where(g[:, 1] > 8, np.linalg.norm(g - [0, 8], axis=1), np.abs(g[:, 0])),
    )
    assert d.max() <= 15.0 and len(g) > 600
    lane_scene = straight_road_scene()
    assert _goals(lane_scene)[0].fallback.tolist() == [False]


def test_free_space_disk_does_not_hide_an_empty_map():
    """The disk is added to the map's candidates or to the fallback's; a map with no candidate still falls back."""
    cfg = GoalConfig(free_space_radius_m=4.0, fallback_radius_m=2.0)
    batch, _ = _goals(_scene([]), cfg)
    g = batch.row(0)
    assert batch.fallback.tolist() == [True]
    behind = g[g[:, 1] < -2.5]  # the 2 m corridor reaches y = -2; only the disk reaches further back
    assert len(behind) > 0 and np.linalg.norm(behind, axis=1).max() <= 4.0
    assert len(np.unique(g, axis=0)) == len(g)
    on_map, _ = _goals(straight_road_scene(), cfg)
    assert on_map.fallback.tolist() == [False]
    assert (np.linalg.norm(on_map.row(0), axis=1) <= 4.0).sum() == len(grid_disk_expected(4.0))


def test_goals_are_invariant_to_rigid_motion():
    from tests.runtime.test_vectoriser import _rigid

    scene = straight_road_scene(heading_rad=0.4)
    a, _ = _goals(scene)
    b, _ = _goals(_rigid(scene, -0.9, (700.0, 1200.0)))
    np.testing.assert_array_equal(a.row(0), b.row(0))


def test_batch_pads_and_masks():
    scene = replace(straight_road_scene(), targets=("1", "2"))
    batch, _ = _goals(scene)
    assert batch.points.shape[0] == 2
    assert batch.mask.sum(1).min() > 0
    assert not batch.points[~batch.mask].any()
