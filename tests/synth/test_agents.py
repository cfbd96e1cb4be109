"""Agents behave physically: on the drivable surface, headings follow motion, velocities match positions."""

from __future__ import annotations

import numpy as np

from densetnt.synth.roads.geometry import distance_to_polyline


def _inside(point: np.ndarray, poly: np.ndarray) -> bool:
    x, y = point
    inside = False
    for (x1, y1), (x2, y2) in zip(poly, np.roll(poly, -1, axis=0)):
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def _past_dead_end(point: np.ndarray, lanes) -> bool:
    """Whether ``point`` (2,) lies straight on past the end of a lane that leads nowhere (the network's edge),
    within that lane's width plus a parking strip of its line: where cars drive on out of the mapped area."""
    for ln in lanes:
        if ln.successors:
            continue
        d = ln.centerline[-1] - ln.centerline[-2]
        u = d / np.hypot(*d)
        rel = point - ln.centerline[-1]
        if rel @ u > 0.0 and abs(rel[0] * u[1] - rel[1] * u[0]) <= (ln.width_m or 3.5) + 2.6:
            return True
    return False


def test_vehicles_stay_on_lanes_driveways_or_parking_strips(scenes):
    """Vehicle states are within their lane width of a lane centreline, or in a driveway (or lot), or in a
    parking strip beside a lane (no further than a lane width plus 2.6 m), or straight on past the end of a
    lane at the network's edge: moving vehicles leave the lanes only to pull in to or out of a parking spot or
    to drive on out of the map. Most moving-vehicle states are on a lane."""
    checked, on_lane = 0, 0
    for scene in scenes[:12]:
        lanes = [ln for ln in scene.map.lanes]
        for t in scene.tracks:
            if t.type != "vehicle":
                continue
            xy = t.states[t.valid, :2][::5]
            moving = np.hypot(*t.states[t.valid, 3:5].T).max() > 0.5
            dist = np.min([distance_to_polyline(xy, ln.centerline) - ln.width_m for ln in lanes], axis=0)
            past_edge = np.array([_past_dead_end(p, lanes) for p in xy], dtype=bool)
            for p, d, past in zip(xy, dist, past_edge):
                if d > 2.6 and not past and not any(_inside(p, dw.points) for dw in scene.map.driveways):
                    raise AssertionError(f"{scene.scenario_id} track {t.id} is {d:.2f} m off the road at {p}")
            if moving:
                checked += len(dist)
                on_lane += int(((dist <= 0.0) | past_edge).sum())
    assert checked > 500 and on_lane / checked > 0.95, (checked, on_lane)


def test_headings_follow_motion_and_velocities_match_positions(scenes):
    head_err, vel_err = [], []
    for scene in scenes:
        for t in scene.tracks:
            both = t.valid[1:] & t.valid[:-1]
            st = t.states
            fd = (st[1:, :2] - st[:-1, :2]) / scene.dt_s
            v = (st[1:, 3:5] + st[:-1, 3:5]) / 2
            fast = both & (np.hypot(*v.T) > 3.0)
            if t.type == "vehicle" and fast.any():
                err = np.angle(np.exp(1j * (np.arctan2(fd[fast, 1], fd[fast, 0]) - st[1:, 2][fast])))
                head_err.extend(np.abs(err))
                vel_err.extend(np.hypot(*(fd[fast] - v[fast]).T))
    assert np.median(head_err) < 0.05 and np.percentile(head_err, 95) < 0.25
    assert np.median(vel_err) < 1.0


def test_speeds_and_accelerations_are_plausible(scenes):
    for scene in scenes:
        for t in scene.tracks:
            speed = np.hypot(*t.states[t.valid, 3:5].T)
            limit = {"vehicle": 35.0, "cyclist": 12.0, "pedestrian": 4.0}.get(t.type, 35.0)  # 60 mph x 1.25 + noise
            assert speed.max() < limit, f"{t.type} at {speed.max():.1f} m/s"


def test_every_agent_type_moves_in_the_set(scenes):
    moving = {"vehicle": 0, "pedestrian": 0, "cyclist": 0}
    parked = 0
    for scene in scenes:
        for t in scene.tracks:
            xy = t.states[t.valid, :2]
            if np.hypot(*(xy.max(0) - xy.min(0))) > 3.0:
                moving[t.type] += 1
            elif t.type == "vehicle":
                parked += 1
    assert all(v >= 3 for v in moving.values()), moving
    assert parked >= 10


def test_tracks_appear_and_disappear_like_a_tracker(scenes):
    fractions = np.array([t.valid.mean() for s in scenes for t in s.tracks])
    assert (fractions < 1.0).mean() > 0.1, "some tracks enter, leave or drop out"
    assert (fractions == 1.0).mean() > 0.3


def test_vehicles_do_not_drive_through_each_other(scenes):
    """No two vehicles' centres come within half a car width of each other at the same step."""
    for scene in scenes:
        cars = [t for t in scene.tracks if t.type == "vehicle"]
        xy = np.stack([t.states[:, :2] for t in cars])  # (V, T, 2)
        valid = np.stack([t.valid for t in cars])
        for step in range(0, scene.num_steps, 5):
            live = np.flatnonzero(valid[:, step])
            p = xy[live, step]
            d = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])
            np.fill_diagonal(d, np.inf)
            assert d.min() > 0.9, f"{scene.scenario_id} step {step}: two vehicles {d.min():.2f} m apart"
