"""Fixed-time traffic-signal plans: phases per group of arms, and the state of each connector lane over time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# state codes used in the simulation; SIGNAL_NAMES maps them to the scene format's names
NO_SIGNAL, GO, PERMISSIVE, CAUTION, STOP, ARROW_GO, ARROW_CAUTION, ARROW_STOP = range(8)
SIGNAL_NAMES = ("unknown", "go", "go", "caution", "stop", "arrow_go", "arrow_caution", "arrow_stop")
CLOSED = (STOP, ARROW_STOP)
AMBER = (CAUTION, ARROW_CAUTION)

PROTECTED_LEFT, LEFT_AMBER, GREEN, AMBER_PHASE, ALL_RED = range(5)


@dataclass(frozen=True)
class SignalPlan:
    """Phases in cycle order: (duration_s, kind, group). ``offset_s`` shifts the cycle against scene time."""

    phases: tuple[tuple[float, int, int], ...]
    offset_s: float
    arrows: bool

    @property
    def cycle_s(self) -> float:
        return float(sum(p[0] for p in self.phases))

    def phase_at(self, t_s: float) -> int:
        t = (t_s + self.offset_s) % self.cycle_s
        ends = np.cumsum([p[0] for p in self.phases])
        return int(np.searchsorted(ends, t, side="right"))

    def phases_at(self, times_s: np.ndarray) -> np.ndarray:
        """(T,) phase index at each time."""
        ends = np.cumsum([p[0] for p in self.phases])
        idx = np.searchsorted(ends, (np.asarray(times_s) + self.offset_s) % self.cycle_s, side="right")
        return np.minimum(idx, len(self.phases) - 1)

    def state(self, phase: int, group: int, turn: str) -> int:
        """State code of a connector of ``group`` making ``turn`` during ``phase``."""
        _, kind, active = self.phases[min(phase, len(self.phases) - 1)]
        left = turn in ("left", "uturn")
        if active != group or kind == ALL_RED:
            return ARROW_STOP if left and self.arrows else STOP
        if kind == PROTECTED_LEFT:
            return ARROW_GO if left else STOP
        if kind == LEFT_AMBER:
            return ARROW_CAUTION if left else STOP
        if kind == GREEN:
            return PERMISSIVE if left else GO
        return CAUTION


def make_plan(rng: np.random.Generator, groups: int, protected: list[bool]) -> SignalPlan:
    """A random fixed-time plan for ``groups`` phase groups; ``protected[g]``: a leading left-turn arrow."""
    phases: list[tuple[float, int, int]] = []
    for g in range(groups):
        if protected[g]:
            phases.append((float(rng.uniform(6.0, 12.0)), PROTECTED_LEFT, g))
            phases.append((3.0, LEFT_AMBER, g))
        phases.append((float(rng.uniform(12.0, 32.0)), GREEN, g))
        phases.append((float(rng.uniform(3.0, 4.5)), AMBER_PHASE, g))
        phases.append((float(rng.uniform(1.0, 2.5)), ALL_RED, g))
    cycle = sum(p[0] for p in phases)
    return SignalPlan(tuple(phases), float(rng.uniform(0.0, cycle)), bool(any(protected)))


def lane_codes(net, times_s: np.ndarray) -> np.ndarray:
    """(T, L + 1) signal state code of every lane (NO_SIGNAL where none; last column a padding lane)."""
    codes = np.zeros((len(times_s), len(net.lanes) + 1), dtype=np.int64)
    for node, plan in net.signal_plans.items():
        phases = plan.phases_at(times_s)
        for lane in net.lanes:
            if lane.node == node and lane.signal_group >= 0:
                table = np.array([plan.state(p, lane.signal_group, lane.turn) for p in range(len(plan.phases))])
                codes[:, lane.index] = table[phases]
    return codes
