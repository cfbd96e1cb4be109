"""Lane-following traffic: IDM car following, stop lines, signals, yielding at junctions, crosswalks.

Every agent moves along its own :class:`~densetnt.synth.traffic.planning.Route`; its state is the route arc length
``s`` (centre of the vehicle) and speed ``v``. Another agent is a leader when its current lane lies on
this agent's route ahead of it; lanes that merge into the route count too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from densetnt.synth.roads.network import CONTROL_SIGNAL, CONTROL_STOP, CONTROL_YIELD, RoadNetwork
from densetnt.synth.traffic import idm
from densetnt.synth.traffic.packing import pack_routes
from densetnt.synth.traffic.route import ROUTE_DS_M, Route
from densetnt.synth.traffic.signals import AMBER, ARROW_GO, CLOSED, GO, PERMISSIVE

HARD_STOP_MPS2 = 5.0
STOP_MARGIN_M = 1.0
YIELD_DECEL_MPS2 = 2.0
PULL_OUT_GAP_S = 3.0
PULL_OUT_GAP_M = 6.0


@dataclass
class Drivers:
    """Per-agent parameters, each (N,)."""

    v_factor: np.ndarray
    accel: np.ndarray
    decel: np.ndarray
    headway: np.ndarray
    min_gap: np.ndarray
    lat_accel: np.ndarray
    length: np.ndarray
    wait_s: np.ndarray
    rolling: np.ndarray
    gap_s: np.ndarray
    noise: np.ndarray
    invisible_to_cars: np.ndarray
    is_car: np.ndarray
    brake_start: np.ndarray


@dataclass
class LaneFacts:
    """Per-lane arrays (L + 1,), the last row a dummy for padding; conflict tables (L + 1, K)."""

    control: np.ndarray
    priority: np.ndarray
    right_on_red: np.ndarray
    conf_lane: np.ndarray
    conf_s_other: np.ndarray
    conf_s_self: np.ndarray
    length: np.ndarray


def lane_facts(net: RoadNetwork, conflicts, right_on_red_nodes: set[int]) -> LaneFacts:
    n = len(net.lanes)
    control = np.array([ln.control for ln in net.lanes] + [0])
    priority = np.array([ln.priority for ln in net.lanes] + [99])
    ror = np.array([ln.turn == "right" and ln.node in right_on_red_nodes for ln in net.lanes] + [False])
    per: dict[int, list[tuple[int, float, float]]] = {}
    for a, b, sa, sb in conflicts:
        per.setdefault(a, []).append((b, sb, sa))
    k = max([len(v) for v in per.values()] + [1])
    conf_lane = np.full((n + 1, k), n)
    conf_s, conf_self = np.zeros((n + 1, k)), np.zeros((n + 1, k))
    for a, items in per.items():
        conf_lane[a, : len(items)] = [b for b, _, _ in items]
        conf_s[a, : len(items)] = [s for _, s, _ in items]
        conf_self[a, : len(items)] = [s for _, _, s in items]
    length = np.array([ln.length_m for ln in net.lanes] + [0.0])
    return LaneFacts(control, priority, ror, conf_lane, conf_s, conf_self, length)


class TrafficSim:
    """Steps N agents on their routes. signal_codes: (T, L + 1) state code per lane and step; blocked:
    (T, C) crossing occupied by a pedestrian; crossing_lane / crossing_s: (C,).

    park_s: (N,) route arc length where an agent comes to rest and stays (a parking spot; inf: drives on to
    the route's end and leaves); depart_s: (N,) simulated time before which an agent stands still (a parked
    car about to pull out; -inf: none). A start speed v0 above the route's speed cap where the agent starts (curve
    and braking envelope) is lowered to it: a driver who had been driving would not be faster there."""

    def __init__(
        self,
        routes: list[Route],
        drivers: Drivers,
        facts: LaneFacts,
        s0: np.ndarray,
        v0: np.ndarray,
        signal_codes: np.ndarray,
        blocked: np.ndarray,
        crossing_lane: np.ndarray,
        crossing_s: np.ndarray,
        rng: np.random.Generator,
        dt_s: float,
        max_decel_mps2: float,
        park_s: np.ndarray | None = None,
        depart_s: np.ndarray | None = None,
    ) -> None:
        n, lanes = len(routes), signal_codes.shape[1]
        self.park_front = (np.full(n, np.inf) if park_s is None else park_s) + drivers.length / 2
        self.depart_s = np.full(n, -np.inf) if depart_s is None else depart_s.astype(np.float64).copy()
        self.starts_parked = np.isfinite(self.depart_s)
        self.d, self.f, self.rng, self.dt, self.max_decel = drivers, facts, rng, dt_s, max_decel_mps2
        self.judge_every = max(1, int(round(0.2 / dt_s)))
        self.p = pack_routes(routes, lanes, drivers.v_factor, drivers.lat_accel, drivers.decel)
        off = self.p.off[:, crossing_lane] if len(crossing_lane) else np.zeros((n, 0))
        self.cross_s = off + crossing_s  # NaN where the route misses the crossing
        self.kind = _gate_kinds(signal_codes, facts)
        self.blocked = blocked
        self.s = s0.astype(np.float64).copy()
        k0 = np.minimum((self.s * (1.0 / ROUTE_DS_M)).astype(np.int64), self.p.m - 1)
        self.v = np.minimum(v0.astype(np.float64), self.p.cap[np.arange(n), k0])
        self.alive = self.s < self.p.length_m - 0.5
        self.next_gate = np.zeros(n, dtype=np.int64)
        self.stop_t, self.stop_at = np.full(n, np.inf), np.full(n, np.inf)
        self.waits = np.zeros(n, dtype=bool)
        self.acc, self.gap_lead, self.v_lead = np.zeros(n), np.full(n, np.inf), np.zeros(n)
        sees = ~(drivers.is_car[:, None] & drivers.invisible_to_cars[None, :])  # (viewer, other)
        np.fill_diagonal(sees, False)
        self.sees_t = np.ascontiguousarray(sees.T)
        self.dummy = lanes - 1
        self.ar = np.arange(n)
        self.half = drivers.length / 2
        self.pair_half = (drivers.length[:, None] + drivers.length[None, :]) / 2

    def run(self, times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Step through ``times_s``; returns s, v (T, N) and alive (T, N) at every time."""
        steps, n = len(times_s), len(self.s)
        out_s, out_v, out_a = np.zeros((steps, n)), np.zeros((steps, n)), np.zeros((steps, n), dtype=bool)
        noise = _ou(self.rng, steps, n, self.dt, 2.0) * self.d.noise
        with np.errstate(invalid="ignore", divide="ignore"):
            for ti, t in enumerate(times_s):
                out_s[ti], out_v[ti], out_a[ti] = self.s, self.v, self.alive
                self._step(ti, float(t), noise[ti])
        return out_s, out_v, out_a

    def _step(self, ti: int, t: float, noise: np.ndarray) -> None:
        d, s, v = self.d, self.s, self.v
        k = np.minimum((s * (1.0 / ROUTE_DS_M)).astype(np.int64), self.p.m - 1)
        cur = self.p.lane[self.ar, k]
        cur_s = self.p.lane_s[self.ar, k] + (s - k * ROUTE_DS_M)
        gap_lead, v_lead, a_lead = self._leaders(
            t, cur, cur_s, self.p.lane2[self.ar, k], self.p.lane2_s[self.ar, k] + (s - k * ROUTE_DS_M)
        )
        self.gap_lead, self.v_lead = gap_lead, v_lead
        if ti % self.judge_every == 0:  # stop lines, signals, yielding, crosswalks: re-judged at ~5 Hz
            self.stop_at = np.minimum(
                s + self.half + np.minimum(self._gates(ti, t), self._crossings(ti)), self.park_front
            )
        gap_obst = self.stop_at - (s + self.half)
        acc = idm.accel(
            v, self.p.cap[self.ar, k], gap_lead, v_lead, a_lead, d.accel, d.decel, d.headway, d.min_gap, self.max_decel
        )
        acc = np.minimum(acc + noise * (v > 1.0), _stopping(v, gap_obst, d.brake_start))
        held = t < self.depart_s
        acc = np.where(held, 0.0, acc)
        self.acc = acc
        v_new = np.where(held, 0.0, np.maximum(v + acc * self.dt, 0.0))
        alive = self.alive
        self.s = np.where(alive, s + 0.5 * (v + v_new) * self.dt, s)
        self.v = np.where(alive, v_new, v)
        self.alive = alive & (self.s < self.p.length_m - 0.5)

    def _leaders(
        self, t: float, cur: np.ndarray, cur_s: np.ndarray, cur2: np.ndarray, cur2_s: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Bumper gap to the nearest agent ahead on the route, its speed and its last acceleration, (N,) each.

        An agent changing lanes (cur2: the lane it is moving from or to) is seen from both lanes. A parked car
        about to pull out is seen by nobody until it goes, and it goes only into a gap (:meth:`_hold_for_gap`).
        """
        ahead = self._ahead(cur, cur_s)  # (N_j, N_i)
        moving_over = np.flatnonzero(cur2 != self.dummy)
        if moving_over.size:
            ahead[moving_over] = np.minimum(
                ahead[moving_over], self._ahead(cur2[moving_over], cur2_s[moving_over], moving_over)
            )
        self._hold_for_gap(t, ahead)
        ahead[t < self.depart_s] = np.inf
        j = np.argmin(ahead, axis=0)
        gap = ahead[j, self.ar]
        found = gap < np.inf
        return gap, np.where(found, self.v[j], 0.0), np.where(found, self.acc[j], 0.0)

    def _hold_for_gap(self, t: float, ahead: np.ndarray) -> None:
        """Postpone the departure of parked cars due to leave while someone on the lane they join would reach
        them within ``PULL_OUT_GAP_S`` (plus a car length), or a car is right in front. ahead: (N_j, N_i)."""
        due = np.flatnonzero((t >= self.depart_s) & (self.s == 0.0) & (self.v == 0.0) & self.starts_parked)
        if due.size == 0:
            return
        behind = (ahead[due] < PULL_OUT_GAP_M + PULL_OUT_GAP_S * self.v[None, :]).any(axis=1)
        blocked = ahead[:, due].min(axis=0) < PULL_OUT_GAP_M
        self.depart_s[due[behind | blocked]] = t + self.dt

    def _ahead(self, lane: np.ndarray, lane_s: np.ndarray, who: np.ndarray | None = None) -> np.ndarray:
        """(J, N) bumper gap from agent i (column) to agent j (row; agents ``who``, default all) on ``lane`` at
        ``lane_s`` when j is ahead on i's route, else inf. Lane tables are stored lane-major for this gather."""
        who = self.ar if who is None else who
        pos = self.p.view_off[lane] + lane_s[:, None]
        ahead = pos - self.s[None, :]
        ok = (
            (pos >= self.p.view_lo[lane] - 1.0)
            & (pos <= self.p.view_hi[lane] + 1.0)
            & (ahead > 0.05)
            & self.sees_t[who]
        )
        ok &= self.alive[who, None]
        return np.where(ok, ahead - self.pair_half[who], np.inf)

    def _gates(self, ti: int, t: float) -> np.ndarray:
        d, v = self.d, self.v
        front = self.s + self.half
        passed = front > self.p.gate_s[self.ar, self.next_gate] + 0.3
        if passed.any():
            self.next_gate = np.minimum(self.next_gate + passed, self.p.gate_s.shape[1] - 1)
            self.stop_t[passed] = np.inf
        gl = self.p.gate_lane[self.ar, self.next_gate]
        dist = self.p.gate_s[self.ar, self.next_gate] - front
        kind = np.where(dist < 100.0, self.kind[ti, gl], G_OPEN)
        room = dist - STOP_MARGIN_M  # where the front should come to rest
        need = v * v / (2.0 * np.maximum(room, 0.1))
        closed = (kind == G_RED) | ((kind == G_AMBER) & (need < 1.3 * d.decel))
        # keep the junction clear: do not enter while the queue ahead leaves no room beyond it
        blocked_exit = (
            (kind != G_OPEN) & (self.v_lead < 2.0) & (self.gap_lead < dist + self.f.length[gl] + 2.0 * self.half + 1.0)
        )
        closed |= blocked_exit & (need < HARD_STOP_MPS2)
        stop_ctl = (kind == G_STOP) | (kind == G_RED_TURN)
        if stop_ctl.any():
            halted = stop_ctl & (dist < d.min_gap + 2.0) & ((v < 0.3) | (d.rolling & (v < 2.5)))
            self.stop_t = np.where(halted & (self.stop_t == np.inf), t, self.stop_t)
            done = stop_ctl & (t - self.stop_t >= d.wait_s)
            closed |= stop_ctl & ~done
        else:
            done = stop_ctl
        looks = (kind == G_PERMISSIVE) | (kind == G_YIELD) | (kind == G_GREEN) | ((kind == G_AMBER) & ~closed)
        yielding = done | (looks & (dist < 60.0) & ((need < YIELD_DECEL_MPS2) | (v < 3.0)))
        q = np.flatnonzero(yielding & self.alive)
        if q.size:
            self.waits[:] = False
            committed = ~closed & (need > YIELD_DECEL_MPS2)
            self.waits[q] = self._threats(q, gl[q], ~closed, committed, dist[q])
        closed |= yielding & self.waits
        closed &= ~((need > HARD_STOP_MPS2) & (room < 2.0 * v))
        return np.where(closed, room, np.inf)

    def _threats(
        self, q: np.ndarray, gl: np.ndarray, proceeding: np.ndarray, committed: np.ndarray, dist: np.ndarray
    ) -> np.ndarray:
        """(Q,) whether a conflicting agent makes agent q wait at its junction entry.

        Agent j is a threat to q when j's route reaches a lane conflicting with q's entry lane and j has not
        yet passed the conflict point, and j is already on that lane, or has priority and is proceeding and
        would be there between q's arrival (accelerating from now) minus j's clearing time and q's gap time
        after it (so would a committed agent of the same priority: one too close to stop), or has the same
        priority and stopped first.
        proceeding, committed: (N,) bool; dist: (Q,) distance of q's front to its stop line.
        """
        f, d = self.f, self.d
        cl = f.conf_lane[gl]  # (Q, K)
        off = self.p.off[:, cl]  # (N, Q, K)
        s = self.s[:, None, None]
        to_conflict = off + f.conf_s_other[gl][None] - s
        half = self.half[:, None, None]
        entered = off - s < half - 1.5  # clearly past the stop line (a car stopped at it may overhang)
        live = (to_conflict > -half - 1.0) & (to_conflict < 70.0) & self.alive[:, None, None]
        p_other, p_me = f.priority[cl][None], f.priority[gl][None, :, None]
        v_other = np.maximum(self.v, 2.0)[:, None, None]
        t_other = np.minimum(
            to_conflict / v_other,  # j may speed up a little: it gets there sooner
            _arrival_s(to_conflict, self.v[:, None, None], 0.5 * d.accel[:, None, None]),
        )
        clear_other = (2.0 * half + 2.0) / v_other
        mine = dist[:, None] + f.conf_s_self[gl]  # (Q, K) metres from q's front to each conflict point
        at = np.minimum(((self.s[q] + self.half[q])[:, None] + mine) / ROUTE_DS_M, self.p.m[q][:, None] - 1)
        v_cap = np.maximum(self.p.cap[q[:, None], at.astype(np.int64)], 2.0)  # q's curve speed there
        v_me = self.v[q][:, None]
        t_me = np.where(
            v_me > v_cap,
            mine / ((v_me + v_cap) / 2),  # slowing down for the turn
            np.maximum(_arrival_s(mine, v_me, d.accel[q][:, None]), mine / v_cap),
        )
        soon = (t_other < t_me[None] + d.gap_s[q][None, :, None]) & (t_other + clear_other + 1.0 > t_me[None])
        higher = ((p_other > p_me) & proceeding[:, None, None] | (p_other >= p_me) & committed[:, None, None]) & soon
        at_line = (self.p.gate_s[self.ar, self.next_gate] - self.s - self.half < d.min_gap + 2.5) & (self.v < 0.5)
        waiting = at_line[:, None] & (self.stop_t[:, None] < self.stop_t[q][None, :])
        # first come, first served only among agents that themselves stopped at a stop line (a green or
        # yielding agent never halted there, and does not queue behind one that did)
        fifo = (p_other == p_me) & waiting[:, :, None] & np.isfinite(self.stop_t[q])[None, :, None]
        # a lower-priority agent standing past its line short of the conflict point waits for q: no threat
        standing = (self.v < 0.5)[:, None, None] & (to_conflict > half + 1.5) & (p_other < p_me)
        threat = live & ((entered & ~standing) | higher | fifo)
        threat[q, np.arange(len(q)), :] = False
        return threat.any(axis=(0, 2))

    def _crossings(self, ti: int) -> np.ndarray:
        """(N,) gap to the nearest crossing ahead that a pedestrian occupies (inf if none or too late to stop)."""
        if self.blocked.shape[1] == 0 or not self.blocked[ti].any():
            return np.full(len(self.s), np.inf)
        cols = np.flatnonzero(self.blocked[ti])
        ahead = self.cross_s[:, cols] - (self.s + self.half)[:, None]
        ok = (ahead > -1.0) & (ahead < 40.0)
        gap = np.where(ok, ahead - 2.5, np.inf).min(axis=1)
        need = self.v**2 / (2.0 * np.maximum(gap, 0.1))
        return np.where(need > 3.0, np.inf, gap)


G_OPEN, G_RED, G_RED_TURN, G_AMBER, G_PERMISSIVE, G_STOP, G_YIELD, G_GREEN = range(8)


def _gate_kinds(codes: np.ndarray, facts: LaneFacts) -> np.ndarray:
    """(T, L + 1) what the entry of each lane asks of an arriving driver at each step (G_* codes)."""
    ctrl = facts.control[None, :]
    kind = np.full(codes.shape, G_OPEN, dtype=np.int8)
    sig = ctrl == CONTROL_SIGNAL
    red = sig & np.isin(codes, CLOSED)
    kind[red & ~facts.right_on_red[None, :]] = G_RED
    kind[red & facts.right_on_red[None, :]] = G_RED_TURN
    kind[sig & np.isin(codes, AMBER)] = G_AMBER
    kind[sig & (codes == PERMISSIVE)] = G_PERMISSIVE
    kind[sig & np.isin(codes, (GO, ARROW_GO))] = G_GREEN
    kind[np.broadcast_to(ctrl == CONTROL_STOP, codes.shape)] = G_STOP
    kind[np.broadcast_to(ctrl == CONTROL_YIELD, codes.shape)] = G_YIELD
    return kind


def _ou(rng: np.random.Generator, steps: int, n: int, dt: float, tau_s: float) -> np.ndarray:
    """(T, N) unit-variance Ornstein-Uhlenbeck noise with time constant tau_s."""
    a = np.exp(-dt / tau_s)
    e = rng.standard_normal((steps, n)) * np.sqrt(1 - a * a)
    out = np.empty((steps, n))
    out[0] = rng.standard_normal(n)
    for t in range(1, steps):
        out[t] = a * out[t - 1] + e[t]
    return out


def _arrival_s(dist_m: np.ndarray, v: np.ndarray, accel: np.ndarray) -> np.ndarray:
    """Time to cover ``dist_m`` from speed ``v`` accelerating at ``accel`` (an optimistic, hence safe, guess)."""
    d = np.maximum(dist_m, 0.0)
    return (np.sqrt(v * v + 2.0 * accel * d) - v) / accel


def _stopping(v: np.ndarray, gap_m: np.ndarray, start_mps2: np.ndarray) -> np.ndarray:
    """(N,) acceleration limit from a place to stop ``gap_m`` ahead: none until stopping there needs more than
    ``start_mps2``, then the constant deceleration that stops the vehicle there."""
    need = v * v / (2.0 * np.maximum(gap_m, 0.05))
    hold = (gap_m < 0.5) & (v < 0.5)
    return np.where(hold, -5.0 * v, np.where(need > start_mps2, -need, np.inf))
