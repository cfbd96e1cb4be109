"""The per-vector feature layout F that the encoder graph takes. Change it only with a new schema version.

Every vector of every polyline has these float32 features, in the target frame:

| index | name | meaning |
|---|---|---|
| 0-1 | start_x, start_y | start point (m) |
| 2-3 | end_x, end_y | end point (m) |
| 4-5 | t_start_s, t_end_s | time of start and end relative to the current step (s, <= 0; 0 for map) |
| 6-10 | kind: agent, lane, road_edge, road_line, crosswalk | one-hot polyline kind |
| 11-14 | agent type: vehicle, pedestrian, cyclist, other | one-hot (agents only) |
| 15 | is_target | the agent being predicted |
| 16 | is_sdc | the self-driving car |
| 17-18 | vx, vy | agent velocity at the end point, local frame (m/s) |
| 19-20 | length_m, width_m | agent box size (m) |
| 21-23 | lane type: vehicle, bike, bus | one-hot (lanes only) |
| 24 | is_intersection | lane inside a junction |
| 25-27 | signal: red, yellow, green | the lane's traffic signal at the current step, 0 if none or unknown |
| 28 | stop_sign | lane controlled by a stop sign |
| 29 | position | vector index within its polyline / V |
"""

from __future__ import annotations

from typing import Final

import numpy as np

NUM_FEATURES: Final = 30
START: Final = slice(0, 2)
END: Final = slice(2, 4)
T_START: Final = 4
T_END: Final = 5
KIND: Final = 6
KINDS: Final = ("agent", "lane", "road_edge", "road_line", "crosswalk")
AGENT_TYPE: Final = 11
IS_TARGET: Final = 15
IS_SDC: Final = 16
VEL: Final = slice(17, 19)
SIZE: Final = slice(19, 21)
LANE_TYPE: Final = 21
IS_INTERSECTION: Final = 24
SIGNAL: Final = 25
STOP_SIGN: Final = 28
POSITION: Final = 29

SIGNAL_CLASS: Final = {
    "stop": 0,
    "arrow_stop": 0,
    "flashing_stop": 0,
    "caution": 1,
    "arrow_caution": 1,
    "flashing_caution": 1,
    "go": 2,
    "arrow_go": 2,
}


def agent_polylines(vectors: np.ndarray, vector_mask: np.ndarray) -> np.ndarray:
    """(..., P) bool: the polylines whose real vectors are of kind agent, of vectors (..., P, V, F) and
    vector_mask (..., P, V) (a padded polyline is neither agent nor map)."""
    return ((vectors[..., KIND] > 0.5) & vector_mask).any(axis=-1)
