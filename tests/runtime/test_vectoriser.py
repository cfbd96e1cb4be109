"""Hand-computed vectoriser cases: frame, cropping, segmenting, agent vectors, invariance, batching."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from densetnt_rt.scene import Lane, MapData, Scene
from densetnt_rt.vectorise import VectoriserConfig, vectorise_scene
from densetnt_rt.vectorise import features as F
from tests.scenes import straight_road_scene, straight_track


def _rigid(scene: Scene, angle_rad: float, shift) -> Scene:
    """Rotate the whole scene by ``angle_rad`` about the world origin, then translate by ``shift``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    rot = np.array([[c, -s], [s, c]])
    move = lambda p: p @ rot.T + np.asarray(shift)  # noqa: E731
    tracks = []
    for t in scene.tracks:
        st = t.states.copy()
        st[:, :2] = move(st[:, :2])
        st[:, 3:5] = st[:, 3:5] @ rot.T
        st[:, 2] += angle_rad
        tracks.append(replace(t, states=st))
    lanes = tuple(replace(l, centerline=move(l.centerline)) for l in scene.map.lanes)
    return replace(scene, tracks=tuple(tracks), map=replace(scene.map, lanes=lanes))


@pytest.mark.parametrize("heading", [0.0, 0.7, np.pi / 2, -2.5, np.pi])
def test_rotation_puts_heading_on_plus_y(heading):
    scene = straight_road_scene(heading_rad=heading, offset=(1234.5, -987.0))
    batch, _ = vectorise_scene(scene, VectoriserConfig())
    target = batch.vectors[0, 0]
    # last history vector: from one step back (1 m behind at 10 m/s) to the origin
    last = int(batch.vector_mask[0, 0].sum()) - 1
    np.testing.assert_allclose(target[last, F.START], [0.0, -1.0], atol=1e-4)
    np.testing.assert_allclose(target[last, F.END], [0.0, 0.0], atol=1e-4)
    np.testing.assert_allclose(target[last, F.VEL], [0.0, 10.0], atol=1e-4)
    assert target[last, F.T_START] == pytest.approx(-0.1) and target[last, F.T_END] == 0.0
    assert target[0, F.T_START] == pytest.approx(-1.0)
    assert (target[: last + 1, F.IS_TARGET] == 1).all()
    assert batch.frames[0].heading_rad == pytest.approx(heading)


def test_cropping_keeps_only_the_submap():
    # lane along +y through the target; the submap circle spans local y in [-50, 110] on the axis
    lane = Lane("l", np.array([[0.0, -200.0], [0.0, 300.0]]))
    near = straight_track("near", (3.0, 109.0), (0.0, 0.0))
    far = straight_track("far", (0.0, 111.0), (0.0, 0.0))
    side = straight_track("side", (79.0, 30.0), (0.0, 0.0))
    out = straight_track("out", (81.0, 30.0), (0.0, 0.0))
    target = straight_track("t", (0.0, -1.0), (0.0, 0.1))
    scene = Scene("crop", 0.1, 10, (target, near, far, side, out), ("t",), MapData(lanes=(lane,)))
    batch, _ = vectorise_scene(scene, VectoriserConfig())
    assert batch.num_agents[0] == 3  # target, near, side
    lane_rows = batch.vectors[0, 3:][batch.vector_mask[0, 3:]]
    ys = np.concatenate([lane_rows[:, 1], lane_rows[:, 3]])
    # segments are kept whole when one of their points is inside: 9 m of slack either way at most
    assert ys.min() >= -50.0 - 9.0 - 1e-6 and ys.max() <= 110.0 + 9.0 + 1e-6
    assert ys.min() <= -49.0 and ys.max() >= 109.0


def test_lane_is_split_into_segments_of_ten_points():
    lane = Lane("l", np.array([[0.0, 0.0], [0.0, 25.0]]))  # 26 points 1 m apart -> 10 + 10 + 8 points
    target = straight_track("t", (0.0, 0.0), (0.0, 1.0))
    scene = Scene("seg", 0.1, 10, (target,), ("t",), MapData(lanes=(lane,)))
    batch, prepared = vectorise_scene(scene, VectoriserConfig())
    assert prepared.seg_points.shape == (3, 10, 2)
    assert batch.vector_mask[0, 1:].sum(1).tolist() == [9, 9, 7]
    seg0 = batch.vectors[0, 1]
    assert (seg0[:9, F.KIND + F.KINDS.index("lane")] == 1).all()
    # segments share end points: the second starts where the first ends
    np.testing.assert_allclose(batch.vectors[0, 1, 8, F.END], batch.vectors[0, 2, 0, F.START], atol=1e-5)
    assert np.linalg.norm(seg0[0, F.END] - seg0[0, F.START]) == pytest.approx(1.0, abs=1e-5)


def test_agent_vectors_bridge_gaps_and_single_observations():
    target = straight_track("t", (0.0, 0.0), (0.0, 1.0))
    gappy = straight_track("g", (5.0, 0.0), (0.0, 2.0))
    st = gappy.states.copy()
    st[[3, 4, 5], 5] = 0.0  # steps 3-5 missing: 11 - 3 = 8 observations -> 7 vectors
    single = straight_track("s", (-5.0, 0.0), (0.0, 0.0))
    st1 = single.states.copy()
    st1[:10, 5] = 0.0  # only the current step observed
    scene = Scene("gaps", 0.1, 10, (target, replace(gappy, states=st), replace(single, states=st1)), ("t",))
    batch, _ = vectorise_scene(scene, VectoriserConfig())
    assert batch.vector_mask[0, 1].sum() == 7
    bridge = batch.vectors[0, 1, 2]  # from step 2 to step 6
    assert bridge[F.T_START] == pytest.approx(-0.8) and bridge[F.T_END] == pytest.approx(-0.4)
    np.testing.assert_allclose(bridge[F.END] - bridge[F.START], [0.0, 0.8], atol=1e-5)
    assert batch.vector_mask[0, 2].sum() == 1
    np.testing.assert_allclose(batch.vectors[0, 2, 0, F.START], batch.vectors[0, 2, 0, F.END])
    assert batch.vectors[0, 2, 0, F.AGENT_TYPE] == 1.0


def test_padding_is_zero_and_masks_agree():
    scene = straight_road_scene()
    batch, _ = vectorise_scene(scene, VectoriserConfig())
    assert not batch.vectors[~batch.vector_mask].any()
    assert (batch.polyline_mask == batch.vector_mask.any(-1)).all()


def test_invariant_to_rigid_motion_of_the_whole_scene():
    scene = straight_road_scene(heading_rad=0.3)
    scene = replace(scene, targets=("1", "2"))
    a, _ = vectorise_scene(scene, VectoriserConfig())
    b, _ = vectorise_scene(_rigid(scene, 1.1, (5000.0, -3000.0)), VectoriserConfig())
    assert a.vectors.shape == b.vectors.shape
    np.testing.assert_array_equal(a.vector_mask, b.vector_mask)
    np.testing.assert_allclose(a.vectors, b.vectors, atol=2e-4)


def test_several_targets_share_one_call_and_pad():
    scene = replace(straight_road_scene(), targets=("1", "2"))
    batch, _ = vectorise_scene(scene, VectoriserConfig())
    assert batch.size == 2 and batch.target_ids == ("1", "2")
    for b in range(2):
        row = batch.row(b)
        alone, _ = vectorise_scene(replace(scene, targets=(scene.targets[b],)), VectoriserConfig())
        np.testing.assert_array_equal(row.vectors, alone.vectors)


def test_future_states_are_never_read():
    scene = straight_road_scene()
    a, _ = vectorise_scene(scene, VectoriserConfig())
    b, _ = vectorise_scene(scene.observed(), VectoriserConfig())
    np.testing.assert_array_equal(a.vectors, b.vectors)


def test_polylines_far_from_every_box_are_skipped_and_the_rest_keep_their_index():
    from densetnt_rt.vectorise.polylines import resample_polylines

    near_a = np.array([[0.0, 0.0], [10.0, 0.0]])
    far = np.array([[500.0, 500.0], [510.0, 500.0], [520.0, 505.0]])
    near_b = np.array([[0.0, 5.0], [0.0, 15.0]])
    boxes = np.array([[-20.0, -20.0, 20.0, 20.0]])
    pts, owner, k = resample_polylines([near_a, far, near_b], 1.0, boxes)
    assert sorted(set(owner.tolist())) == [0, 2]  # indices into the input, the far one skipped
    alone, alone_owner, alone_k = resample_polylines([near_a, near_b], 1.0, boxes)
    np.testing.assert_allclose(pts, alone, atol=1e-9)
    np.testing.assert_array_equal(k, alone_k)
    np.testing.assert_array_equal(owner, np.array([0, 2])[alone_owner])
    none = resample_polylines([far], 1.0, boxes)
    assert all(len(a) == 0 for a in none)
