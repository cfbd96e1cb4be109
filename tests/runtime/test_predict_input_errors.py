"""An in-memory scene that cannot be predicted is refused by `Predictor.predict` with one line naming the field,
not with a KeyError or an index error from deep inside the vectoriser."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from densetnt_rt.errors import InputError
from densetnt_rt.scene.model import HEADING, VALID


def _edit_target(scene, column: int, value: float):
    tid, c = scene.targets[0], scene.current_index

    def states(t):
        s = t.states.copy()
        if t.id == tid:
            s[c, column] = value
        return s

    return replace(scene, tracks=tuple(replace(t, states=states(t)) for t in scene.tracks))


def test_a_target_that_is_not_a_track(example, predictor):
    with pytest.raises(InputError, match=r"^frame-7: targets\[1\]: 'ghost' is not the id of a track$"):
        predictor.predict(replace(example, targets=(example.targets[0], "ghost")), "frame-7")


@pytest.mark.parametrize(("column", "value"), [(VALID, 0.0), (HEADING, np.nan)])
def test_a_target_not_observed_now(example, predictor, column, value):
    tid, c = example.targets[0], example.current_index
    with pytest.raises(
        InputError, match=rf"^<scene>: targets\[0\]: track '{tid}' has no valid state at current_index {c}$"
    ):
        predictor.predict(_edit_target(example, column, value))


def test_a_lane_type_outside_the_vocabulary(example, predictor):
    lanes = (replace(example.map.lanes[0], type="undefined"),) + example.map.lanes[1:]
    lane_id = example.map.lanes[0].id
    with pytest.raises(
        ValueError, match=rf"map.lanes\[0\] \(id {lane_id}\).type: 'undefined' is not one of vehicle, bike, bus"
    ):
        predictor.predict(replace(example, map=replace(example.map, lanes=lanes)))
