"""The future is not a function of the history: on one road network, agents with nearly the same history
end at clearly different places 8 s later (turns, lane changes, stops, yielding)."""

from __future__ import annotations

import numpy as np

from densetnt.synth import SynthConfig, generate_scene


def _vehicle_futures(n_scenes: int):
    """(history (11, 2) in the frame of the current pose, final position (2,), current speed) of vehicles
    fully observed, all from one fixed road network."""
    cfg = SynthConfig(map_seed=21)
    out = []
    for seed in range(n_scenes):
        scene = generate_scene(seed, cfg)
        for t in scene.tracks:
            if t.type != "vehicle" or not t.valid.all():
                continue
            st = t.states
            speed = float(np.hypot(*st[10, 3:5]))
            if speed < 3.0:
                continue
            out.append((st[:11, :2], st[10, :2], st[10, 2], speed, st[90, :2]))
    return out


def test_similar_histories_end_at_clearly_different_positions():
    items = _vehicle_futures(24)
    assert len(items) > 40
    spreads = []
    for i, (hist_a, pos_a, head_a, v_a, end_a) in enumerate(items):
        for hist_b, pos_b, head_b, v_b, end_b in items[i + 1 :]:
            same_place = np.hypot(*(pos_a - pos_b)) < 4.0 and abs(np.angle(np.exp(1j * (head_a - head_b)))) < 0.2
            if same_place and abs(v_a - v_b) < 2.0 and np.abs((hist_a - pos_a) - (hist_b - pos_b)).max() < 3.0:
                spreads.append(float(np.hypot(*(end_a - end_b))))
    assert len(spreads) >= 5, "several pairs with nearly the same history"
    assert max(spreads) > 15.0, f"final positions differ by at most {max(spreads):.1f} m"
    assert np.mean(np.array(spreads) > 5.0) > 0.3
