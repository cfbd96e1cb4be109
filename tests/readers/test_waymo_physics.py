"""The Waymo reader checked against physics on the real files, independently of its own decoding: recorded
velocities agree with differenced positions and headings with the direction of motion. A swapped or misnumbered
field (x/y, velocity_x/velocity_y, heading, timestamps) breaks these, whatever the reader's own tests expect."""

from __future__ import annotations

import numpy as np
import pytest

from densetnt_rt.readers import waymo
from densetnt_rt.scene.model import HEADING, VALID, VX, VY, X, Y


def _scenes(shared_data):
    files = (
        sorted((shared_data / "waymo").glob("*.tfrecord*")) + sorted((shared_data / "waymo_gd").glob("*.tfrecord*"))[:6]
    )
    if not files:
        pytest.skip("no Waymo files in the shared data")
    return [s for f in files for s in waymo.read_file(f)]


def _pairs(scene):
    """(velocity from positions, recorded velocity at the midpoint, heading, speed) over consecutive valid steps of
    moving vehicles: (M, 2), (M, 2), (M,), (M,)."""
    diff, rec, head, speed = [], [], [], []
    for t in scene.tracks:
        if t.type != "vehicle":
            continue
        s = t.states
        ok = (s[1:, VALID] > 0.5) & (s[:-1, VALID] > 0.5)
        v = (s[1:, [X, Y]] - s[:-1, [X, Y]]) / scene.dt_s
        mid = 0.5 * (s[1:, [VX, VY]] + s[:-1, [VX, VY]])
        fast = ok & (np.hypot(*mid.T) > 5.0)
        diff.append(v[fast])
        rec.append(mid[fast])
        head.append(s[1:, HEADING][fast])
        speed.append(np.hypot(*mid[fast].T))
    return (np.concatenate(diff), np.concatenate(rec), np.concatenate(head), np.concatenate(speed))


def test_recorded_velocity_is_the_derivative_of_recorded_position(shared_data):
    diffs, recs = [], []
    for scene in _scenes(shared_data):
        d, r, _, _ = _pairs(scene)
        diffs.append(d)
        recs.append(r)
    d, r = np.concatenate(diffs), np.concatenate(recs)
    assert len(d) > 1000
    err = np.hypot(*(d - r).T)
    # labelled tracks are smooth: the median step disagrees by centimetres per second, nearly all within 1 m/s
    assert np.median(err) < 0.3 and np.mean(err < 1.0) > 0.95, (np.median(err), np.mean(err < 1.0))
    swapped = np.hypot(*(d - r[:, ::-1]).T)  # what velocity_x/velocity_y swapped would give
    assert np.median(swapped) > 10 * np.median(err)


def test_vehicle_heading_points_along_the_motion(shared_data):
    heads, motion = [], []
    for scene in _scenes(shared_data):
        d, _, h, _ = _pairs(scene)
        heads.append(h)
        motion.append(np.arctan2(d[:, 1], d[:, 0]))
    h, m = np.concatenate(heads), np.concatenate(motion)
    off = np.abs(np.angle(np.exp(1j * (h - m))))
    assert np.median(off) < 0.05 and np.mean(off < 0.3) > 0.95, (np.median(off), np.mean(off < 0.3))


def test_steps_are_a_tenth_of_a_second(shared_data):
    assert {round(s.dt_s, 3) for s in _scenes(shared_data)} == {0.1}
