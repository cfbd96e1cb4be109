"""Car following: the intelligent driver model (Treiber, Hennecke, Helbing 2000) with the constant-
acceleration heuristic of the ACC model (Kesting, Treiber, Helbing 2010), vectorised over agents.

IDM: accel = a * (1 - (v / v0)^delta - (s* / gap)^2), s* = s0 + v T + v dv / (2 sqrt(a b)), dv = v - v_leader.
The ACC blend keeps IDM's behaviour but does not over-react when a leader cuts in close yet is not
slower: drivers brake only as hard as matching the leader's speed within the gap requires.
"""

from __future__ import annotations

import numpy as np

DELTA = 2.0  # the paper's 4 keeps full acceleration almost up to v0; recorded Waymo pull-aways taper off earlier
COOLNESS = 0.99


def desired_gap(
    v: np.ndarray, dv: np.ndarray, a: np.ndarray, b: np.ndarray, headway_s: np.ndarray, min_gap_m: np.ndarray
) -> np.ndarray:
    """(N,) s* in metres."""
    return min_gap_m + np.maximum(0.0, v * headway_s + v * dv / (2.0 * np.sqrt(a * b)))


def free_accel(v: np.ndarray, v0: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) free-road term; above v0 the vehicle brakes, at most at its comfortable rate b."""
    return np.maximum(a * (1.0 - (v / np.maximum(v0, 0.5)) ** DELTA), -b)


def cah(v: np.ndarray, v_lead: np.ndarray, a_lead: np.ndarray, gap_m: np.ndarray, a: np.ndarray) -> np.ndarray:
    """(N,) constant-acceleration heuristic: the acceleration that just avoids a crash if the leader keeps
    its current acceleration (capped at ours) and nobody brakes harder."""
    al = np.minimum(a_lead, a)
    gap = np.clip(gap_m, 0.05, 1e4)
    first = v_lead * (v - v_lead) <= -2.0 * gap * al
    with np.errstate(divide="ignore", invalid="ignore"):
        a1 = v * v * al / (v_lead * v_lead - 2.0 * gap * al)
    a2 = al - np.maximum(v - v_lead, 0.0) ** 2 / (2.0 * gap)
    return np.where(first, np.nan_to_num(a1, nan=0.0, posinf=0.0, neginf=-10.0), a2)


def accel(
    v: np.ndarray,
    v0: np.ndarray,
    gap_m: np.ndarray,
    v_lead: np.ndarray,
    a_lead: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    headway_s: np.ndarray,
    min_gap_m: np.ndarray,
    max_decel_mps2: float,
) -> np.ndarray:
    """(N,) ACC-model acceleration behind a leader ``gap_m`` ahead (inf: none), clipped to [-max_decel, a]."""
    s_star = desired_gap(v, v - v_lead, a, b, headway_s, min_gap_m)
    a_idm = free_accel(v, v0, a, b) - a * (s_star / np.maximum(gap_m, 0.05)) ** 2
    a_cah = cah(v, v_lead, a_lead, gap_m, a)
    blend = (1 - COOLNESS) * a_idm + COOLNESS * (a_cah + b * np.tanh((a_idm - a_cah) / b))
    return np.clip(np.where(a_idm >= a_cah, a_idm, blend), -max_decel_mps2, a)
