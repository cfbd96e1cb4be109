"""``VectoriserConfig.lane_route``: every map segment's relation to the target's lane over the lane graph, checked
on a hand-built chain of straight lanes where the route distance of a point is its x minus the target's."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from densetnt_rt.scene import Lane, MapData, Polyline, Scene
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene
from densetnt_rt.vectorise.lane_route import (
    BEHIND_M,
    NUM_ROUTE_FEATURES,
    ROUTE_SCALE_M,
    inferred_successors,
    lane_graph,
    lane_route_features,
)
from densetnt_rt.vectorise.prepared import map_geometry
from densetnt_rt.vectorise.scene_row import scene_row
from densetnt_rt.vectorise.vectoriser import target_frame, vectorise_targets
from tests.scenes import straight_track

CFG = VectoriserConfig(lane_route=True)
TARGET_X = 20.0


def _lane(lane_id: str, x0: float, y: float, **links) -> Lane:
    return Lane(lane_id, np.array([[x0, y], [x0 + 50.0, y]]), **links)


def chain_scene(links: bool = True) -> Scene:
    """P -> A -> B -> C along y = 0 (the target on A at x = 20 m, heading +x), L (y = 3.5 m, A's left
    neighbour) -> M, X parallel at y = 30 m and linked to nothing, and a road edge."""
    k = (lambda **kw: kw) if links else (lambda **kw: {})
    lanes = (
        _lane("P", -50.0, 0.0, **k(successors=("A",))),
        _lane("A", 0.0, 0.0, **k(predecessors=("P",), successors=("B",), left_neighbors=("L",))),
        _lane("B", 50.0, 0.0, **k(predecessors=("A",), successors=("C",))),
        _lane("C", 100.0, 0.0, **k(predecessors=("B",))),
        _lane("L", 0.0, 3.5, **k(successors=("M",), right_neighbors=("A",))),
        _lane("M", 50.0, 3.5, **k(predecessors=("L",))),
        _lane("X", 50.0, 30.0),
    )
    edge = Polyline("edge", np.array([[-50.0, -2.0], [150.0, -2.0]]), "road_edge")
    target = straight_track("1", (TARGET_X - 10.0, 0.0), (10.0, 0.0))
    return Scene("chain", 0.1, 10, (target,), ("1",), MapData(lanes=lanes, road_edges=(edge,)))


def _features(scene: Scene, config: VectoriserConfig = CFG):
    """(prepared, (S, R) features of every prepared segment, (S,) lane id or "" per segment, (S,) mean x)."""
    prepared = prepare_scene(scene, config)
    every = np.arange(len(prepared.seg_points))
    feats = lane_route_features(prepared, target_frame(prepared, "1"), every)
    ids = [l.id for l in scene.map.lanes]
    lane_of = np.array([ids[i] if i >= 0 else "" for i in prepared.seg_lane])
    m = prepared.seg_mask
    x = (prepared.seg_points[..., 0] * m).sum(1) / m.sum(1)
    return prepared, feats, lane_of, x


def test_reachable_lanes_carry_their_route_distance_hops_and_lane_change():
    _, f, lane, x = _features(chain_scene())
    assert f.shape == (len(lane), NUM_ROUTE_FEATURES) and f.dtype == np.float32
    ahead = x - TARGET_X >= -BEHIND_M
    on_route = np.isin(lane, ["A", "B", "C", "L", "M"]) & ahead
    assert on_route.sum() > 10 and (~on_route).sum() > 10
    np.testing.assert_array_equal(f[:, 0], on_route.astype(np.float32))
    want = np.clip(x - TARGET_X, -0.1 * ROUTE_SCALE_M, None) / ROUTE_SCALE_M
    np.testing.assert_allclose(f[on_route, 1], want[on_route], atol=1e-4)
    hops = {"A": 0.0, "B": 0.25, "C": 0.5, "L": 0.0, "M": 0.25}
    np.testing.assert_array_equal(f[on_route, 2], [hops[i] for i in lane[on_route]])
    np.testing.assert_array_equal(f[on_route, 3], np.isin(lane[on_route], ["L", "M"]))
    assert not f[~on_route, :4].any()  # P (behind), X (not linked), the road edge, A behind the target
    assert (f[:, 4] == 1.0).all()


def test_a_map_without_links_routes_along_the_links_its_geometry_implies():
    """The converter of waymo_gd dropped every link: successors come from where lanes start and end (no
    neighbours, so L and M are a lane change away no more), and the same routes come out along them."""
    given, inferred = _features(chain_scene()), _features(chain_scene(links=False))
    lane, f_given, f_inferred = given[2], given[1], inferred[1]
    straight = np.isin(lane, ["P", "A", "B", "C", "X", ""])
    np.testing.assert_allclose(f_inferred[straight], f_given[straight], atol=1e-6)
    assert not f_inferred[~straight, :4].any() and f_given[~straight, 0].sum() >= 8  # L ahead, M
    succ, side, known = lane_graph(chain_scene(links=False))
    assert known and succ == ((1,), (2,), (3,), (), (5,), (), ()) and side == ((),) * 7


def test_inferred_links_are_the_given_ones_of_a_synthetic_map():
    from densetnt.synth import generate_scene

    for seed in (3, 300001):
        lanes = generate_scene(seed, target_type="vehicle").map.lanes
        index = {lane.id: i for i, lane in enumerate(lanes)}
        given = {(i, index[s]) for i, lane in enumerate(lanes) for s in lane.successors if s in index}
        got = {(i, j) for i, row in enumerate(inferred_successors(lanes)) for j in row}
        assert len(given) > 10
        assert len(got & given) / len(given) >= 0.98 and len(got & given) / len(got) >= 0.95


def test_no_lane_near_the_target_or_no_lanes_at_all_give_zeros():
    scene = chain_scene()
    far = replace(scene, tracks=(straight_track("1", (10.0, 15.0), (10.0, 0.0)),))  # 11.5 m from L, 15 m from X
    _, f, _, _ = _features(far)
    assert not f[:, :4].any() and (f[:, 4] == 1.0).all()
    bare = replace(scene, map=replace(scene.map, lanes=()))
    _, f, _, _ = _features(bare)
    assert len(f) > 0 and not f.any()


def test_a_target_heading_against_its_lane_is_on_none_of_it():
    scene = chain_scene()
    back = replace(scene, tracks=(straight_track("1", (30.0, 0.0), (-10.0, 0.0)),))
    _, f, _, _ = _features(back)
    assert not f[:, :4].any()


@pytest.mark.parametrize("frame", ["target", "polyline"])
def test_the_scene_row_and_the_per_target_rows_give_every_polyline_the_same_routes(frame):
    from densetnt.synth import generate_scene

    scene = generate_scene(300001, target_type="vehicle")
    prepared = prepare_scene(scene, replace(CFG, frame=frame))
    batch = vectorise_targets(prepared, prepared.target_ids)
    row = scene_row(prepared, prepared.target_ids)
    assert batch.routes is not None and row.routes is not None and len(row.routes) == len(prepared.target_ids) >= 3
    for b, routes in enumerate(row.routes):
        real = batch.polyline_mask[b]
        assert routes.shape == (int(real.sum()), NUM_ROUTE_FEATURES)
        np.testing.assert_array_equal(batch.routes[b, real], routes)
        assert not batch.routes[b, ~real].any()
        assert routes[:, 0].sum() > 0  # every synthetic target drives on a lane


def _routes_by_first_point(prepared, target_id: str) -> dict[tuple[float, float], np.ndarray]:
    """{a segment's first point (rounded): its (R,) route features} for one target (the two ways of preparing
    a frame order and cut segments differently)."""
    every = np.arange(len(prepared.seg_points))
    feats = lane_route_features(prepared, target_frame(prepared, target_id), every)
    return {tuple(np.round(prepared.seg_points[i, 0], 6)): feats[i] for i in every}


def test_frames_of_one_map_share_its_lane_graph_and_route_as_a_cold_frame_does():
    """A stream prepares each frame from the map's MapGeometry: the lane graph is the one built with it (not
    rebuilt per frame, inferred links included), and every target's routes equal a cold prepare's."""
    from densetnt.synth import generate_scene

    for scene in (generate_scene(300001, target_type="vehicle"), chain_scene(links=False)):
        geometry = map_geometry(scene, CFG)
        assert geometry.lane_graph is not None and geometry.lane_graph == lane_graph(scene)
        kept, cold = prepare_scene(scene, CFG, geometry=geometry), prepare_scene(scene, CFG)
        assert kept.lane_graph is geometry.lane_graph
        for tid in scene.targets:
            kept_rows, cold_rows = (_routes_by_first_point(prep, tid) for prep in (kept, cold))
            common = kept_rows.keys() & cold_rows.keys()
            assert len(common) >= 0.9 * len(cold_rows)
            for key in common:
                np.testing.assert_allclose(kept_rows[key], cold_rows[key], atol=1e-5)
    assert map_geometry(chain_scene(), VectoriserConfig()).lane_graph is None


def test_without_lane_route_nothing_is_computed():
    prepared = prepare_scene(chain_scene(), VectoriserConfig())
    assert prepared.lane_graph is None
    assert vectorise_targets(prepared, ("1",)).routes is None
    with pytest.raises(ValueError, match="lane_route"):
        lane_route_features(prepared, target_frame(prepared, "1"), np.arange(3))
