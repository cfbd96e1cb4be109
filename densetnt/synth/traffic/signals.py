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


def closed_for_s(net, lane_index: int, t_s: float) -> float:
    """How long the signal of connector lane ``lane_index`` has shown stop at time ``t_s`` (s; 0 when it shows
    anything else or has no signal)."""
    lane = net.lanes[lane_index]
    plan = net.signal_plans.get(lane.node)
    if plan is None or lane.signal_group < 0:
        return 0.0
    t = (t_s + plan.offset_s) % plan.cycle_s
    starts = np.concatenate([[0.0], np.cumsum([p[0] for p in plan.phases])])
    k = plan.phase_at(t_s)
    total, back = t - starts[k], 0
    while plan.state(k, lane.signal_group, lane.turn) in CLOSED and back < len(plan.phases):
        back += 1
        k = (k - 1) % len(plan.phases)
        if plan.state(k, lane.signal_group, lane.turn) not in CLOSED:
            return float(total)
        total += plan.phases[k][0]
    return float(total) if back else 0.0


def open_for_s(net, lane_index: int, t_s: float) -> tuple[float, float]:
    """(how long the signal of ``lane_index`` has not shown stop at ``t_s``, how long it showed stop before
    that), in s; (0, 0) when it shows stop now or has no signal."""
    lane = net.lanes[lane_index]
    plan = net.signal_plans.get(lane.node)
    if plan is None or lane.signal_group < 0 or plan.state(plan.phase_at(t_s), lane.signal_group, lane.turn) in CLOSED:
        return 0.0, 0.0
    t = (t_s + plan.offset_s) % plan.cycle_s
    k = plan.phase_at(t_s)
    elapsed = t - float(np.sum([p[0] for p in plan.phases[:k]]))
    for _ in range(len(plan.phases)):
        k = (k - 1) % len(plan.phases)
        if plan.state(k, lane.signal_group, lane.turn) in CLOSED:
            break
        elapsed += plan.phases[k][0]
    red = 0.0
    for _ in range(len(plan.phases)):
        if plan.state(k, lane.signal_group, lane.turn) not in CLOSED:
            break
        red += plan.phases[k][0]
        k = (k - 1) % len(plan.phases)
    return float(elapsed), float(red)


MAJOR_GREEN_S = (35.0, 75.0)  # green time ranges (s) of the major road's and the minor roads' phases
MINOR_GREEN_S = (12.0, 30.0)


def make_plan(
    rng: np.random.Generator, groups: int, protected: list[bool], major: list[bool] | None = None
) -> SignalPlan:
    """A random fixed-time plan for ``groups`` phase groups; ``protected[g]``: a leading left-turn arrow;
    ``major[g]``: the group serves the major road, whose green lasts longer (most of the cycle, as on real
    arterials)."""
    phases: list[tuple[float, int, int]] = []
    for g in range(groups):
        if protected[g]:
            phases.append((float(rng.uniform(6.0, 12.0)), PROTECTED_LEFT, g))
            phases.append((3.0, LEFT_AMBER, g))
        green = MAJOR_GREEN_S if major is not None and major[g] else MINOR_GREEN_S
        phases.append((float(rng.uniform(*green)), GREEN, g))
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
