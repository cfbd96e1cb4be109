"""At the edge of the synthetic network the road goes on: routes continue straight past a dead end, so cars
drive on out of sensor range instead of vanishing (or braking) where the map stops."""

from __future__ import annotations

import numpy as np

from densetnt.synth.traffic.planning import RawRoute, _beyond_the_map


def _raw() -> RawRoute:
    pts = np.array([[0.0, 0.0], [3.0, 4.0], [6.0, 8.0]])  # heading (0.6, 0.8), 5 m per step
    return RawRoute(
        pts, np.array([7, 7, 7]), np.array([0.0, 5.0, 10.0]), np.array([-1, 2, -1]), np.array([0.0, 1.0, 0.0])
    )


def test_route_goes_on_straight_past_a_dead_end_on_its_last_lane():
    out = _beyond_the_map(_raw(), 20.0)
    assert len(out.points) == 3 + 20
    np.testing.assert_allclose(out.points[-1], [6.0 + 0.6 * 20, 8.0 + 0.8 * 20])
    np.testing.assert_allclose(np.hypot(*np.diff(out.points[2:], axis=0).T), 1.0)
    assert (out.lane[3:] == 7).all() and (out.lane2[3:] == -1).all()
    np.testing.assert_allclose(out.lane_s[3:], 10.0 + np.arange(1, 21))


def test_nothing_to_add_leaves_the_route_alone():
    raw = _raw()
    assert _beyond_the_map(raw, 0.0) is raw


def test_fast_cars_are_still_there_8_s_later(monkeypatch):
    """Almost every vehicle moving at >= 10 m/s now is still simulated 8 s later (the tracker may have lost it,
    the world has not). With routes that ended at the network's edge, 62 % of these 94 cars were (89 % now)."""
    import densetnt.synth.scene.generator as gen
    from densetnt.synth import SynthConfig

    seen = []
    orig = gen.visibility

    def spy(rng, cfg, truth, sdc):
        c = cfg.current_index
        seen.extend(
            bool(t.alive[c + 80]) for t in truth if t.type == "vehicle" and t.alive[c] and np.hypot(*t.vel[c]) >= 10.0
        )
        return orig(rng, cfg, truth, sdc)

    monkeypatch.setattr(gen, "visibility", spy)
    for k in range(12):
        gen.generate_scene(3000 + k, SynthConfig(scenes_per_map=2))
    assert len(seen) > 50 and np.mean(seen) > 0.85, (len(seen), np.mean(seen))
