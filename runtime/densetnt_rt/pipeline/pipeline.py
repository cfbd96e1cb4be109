"""The three-stage DenseTNT decoding around the graphs: score at 3 s, NMS, score all N prefixes at 5 s,
NMS, score the N^2 prefixes at 8 s best first (until no unscored one can change the top K), NMS, rank the goal
sets, complete the top K, back to the world."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import cast

import numpy as np

from densetnt_rt.backend import DEFAULT_HORIZONS_S, NUM_SLOTS, PADDED_LOG_PROB, Backend, SharedContext
from densetnt_rt.goals import GoalBatch
from densetnt_rt.pipeline.coarse import CoarseLattice, coarse_lattice
from densetnt_rt.pipeline.config import DecodeConfig
from densetnt_rt.pipeline.encode import Encoded, encode_rows, stack_encoded
from densetnt_rt.pipeline.keys import cut_to_goals
from densetnt_rt.pipeline.nms import keep_relevant, nms_goals, refine_goals
from densetnt_rt.pipeline.ranking import joint_log_scores, mode_probabilities, top_k_sets
from densetnt_rt.pipeline.reach import (
    compact,
    extrapolated_centres,
    interval_speed_mps,
    reach_cut,
    reach_radius_m,
    renormalise_rows,
    scatter,
)
from densetnt_rt.pipeline.smooth import smooth_trajectories
from densetnt_rt.timing import NO_TIMER
from densetnt_rt.vectorise import VectorBatch


@dataclass(frozen=True)
class Decoded:
    """Per-batch result in the target frames.

    trajectories: (B, K, T, 2) float32 local; probabilities: (B, K) float64; goal_sets: (B, K, 3, 2) local;
    log_scores: (B, K) joint log-scores; heatmap: (B, G) float64 marginal probability of each candidate at 8 s
    over the prefixes the 8 s stage scored (for pictures); stage_goals: three arrays (B, N), (B, N, N),
    (B, N^2, N) of candidate indices selected at each stage (-1 at 8 s for prefixes it did not need to score;
    with ``coarse_stride`` > 1 the coarse picks, before the chosen sets' goals were refined).
    """

    trajectories: np.ndarray
    probabilities: np.ndarray
    goal_sets: np.ndarray
    log_scores: np.ndarray
    heatmap: np.ndarray
    stage_goals: tuple[np.ndarray, np.ndarray, np.ndarray]


def _score(
    backend: Backend, stage: int, goals: GoalBatch, index: np.ndarray, enc: Encoded, prefixes, pmask_prefix
) -> np.ndarray:
    """(B, M, G) log-probabilities of the targets' candidates ``goals`` (``index`` (B, G) into their full
    candidates) under each of their M prefixes: from the scene's shared goal contexts when the targets have them
    (:mod:`~densetnt_rt.pipeline.shared_context`; a batch's contexts read in one lookup), else one scorer call
    over the elements near the goals."""
    stage_arr, prefixes = np.array([stage], dtype=np.int64), prefixes.astype(np.float32)
    tctx = np.ascontiguousarray(enc.ctx[:, stage])
    if enc.cache is not None and enc.slots is not None:
        shared = cast(SharedContext, backend)
        bi, gi = np.nonzero(goals.mask)  # the real candidates; padded ones get zero contexts
        context = np.zeros((*goals.mask.shape, enc.cache.hidden), np.float32)  # (B, G, H)
        context[bi, gi] = enc.cache.lookup(shared, stage, enc.slots[bi, index[bi, gi]])
        args = (stage_arr, goals.points, goals.mask, context, tctx, prefixes, pmask_prefix)
        if getattr(shared, "context_reads_elements", False):
            elements = (np.ascontiguousarray(enc.feats[:, stage]), enc.scored_pmask)
            return shared.score_context(*args, *elements, *_routes(backend, enc))
        return shared.score_context(*args)
    # a goal_route model's scorer also reads the target's distribution over all its map elements: no cut
    radius_m = 0.0 if getattr(backend, "context_reads_elements", False) else enc.radius_m
    feats, pmask = cut_to_goals(enc.feats, enc.scored_pmask, goals.points, radius_m, goals.mask)
    return backend.score_goals(
        stage_arr,
        goals.points,
        goals.mask,
        feats[:, stage],
        pmask,
        tctx,
        prefixes,
        pmask_prefix,
        *_routes(backend, enc),
    )


def _routes(backend: Backend, enc: Encoded) -> tuple[np.ndarray, ...]:
    """(the targets' element_routes (B, P, R),) for a backend whose scorers read them, else ()."""
    if not getattr(backend, "reads_routes", False):
        return ()
    if enc.routes is None:
        raise ValueError("a goal_route=lane model needs the vectoriser's lane route features (lane_route)")
    return (np.ascontiguousarray(enc.routes),)


@dataclass(frozen=True)
class _Stage:
    """One stage's scores over the candidates it scored (packed to the front of each row).

    log_probs: (B, M, G') float32, each row normalised over its own candidates ``rows`` (B, M, G') bool (those in
    reach of its start point; PADDED_LOG_PROB elsewhere); goals: the (B, G') scored candidates (points float32,
    mask bool); index: (B, G') int64 position of each in the full (B, G) grid (masked entries point at 0).
    """

    log_probs: np.ndarray
    rows: np.ndarray
    goals: GoalBatch
    index: np.ndarray

    def to_grid(self, values: np.ndarray, num_goals: int, fill: float) -> np.ndarray:
        """(B, G') values of the scored candidates -> (B, G) on the full grid, ``fill`` elsewhere."""
        return scatter(values[:, None], self.index, self.goals.mask, num_goals, fill)[:, 0]


def _score_reachable(
    backend: Backend,
    stage: int,
    goals: GoalBatch,
    enc: Encoded,
    prefixes,
    pmask_prefix,
    starts: np.ndarray,
    speed_mps: np.ndarray,
    dt_s: float,
    cfg: DecodeConfig,
    velocity_mps: np.ndarray,
) -> _Stage:
    """One stage scored over the candidates in reach of ``starts`` (B, M, 2) at speeds ``speed_mps`` (B, M)
    over ``dt_s`` when ``cfg.reach_m`` > 0, else over all of them: one call over the union of the rows' disks,
    each row then normalised over its own disk. The rest count as zero probability and never enter NMS or
    ranking (which work on the scored candidates only). velocity_mps (B, M, 2): each start's velocity, where
    ``cfg.reach_center`` "extrapolated" centres its disk after ``dt_s``."""
    if cfg.reach_m <= 0:
        if (goals.mask[:, 1:] & ~goals.mask[:, :-1]).any():  # holes (a coarse decode's): score the rest only
            goals, index = compact(goals, goals.mask)
        else:
            index = np.broadcast_to(np.arange(goals.mask.shape[1]), goals.mask.shape)
        lp = _score(backend, stage, goals, index, enc, prefixes, pmask_prefix)
        return _Stage(lp, np.broadcast_to(goals.mask[:, None], lp.shape), goals, index)
    radius = reach_radius_m(cfg.reach_m, cfg.reach_speed_factor, speed_mps, dt_s, cfg.reach_accel_mps2)
    centres = extrapolated_centres(starts, velocity_mps, dt_s) if cfg.reach_center == "extrapolated" else None
    sub, index, rows = reach_cut(goals, starts, radius, centres, cfg.reach_m)  # rows (B, M, G'): each row's own
    lp = _score(backend, stage, sub, index, enc, prefixes, pmask_prefix)
    return _Stage(renormalise_rows(lp, rows, PADDED_LOG_PROB), rows, sub, index)


def decode(
    backend: Backend,
    vectors: VectorBatch | None,
    goals: GoalBatch,
    speed_mps: np.ndarray,
    cfg: DecodeConfig,
    timer=NO_TIMER,
    horizons_s: tuple[float, ...] = DEFAULT_HORIZONS_S,
    encoded: list[Encoded] | None = None,
    batched: bool = False,
    velocity_mps: np.ndarray | None = None,
) -> Decoded:
    """Run the whole algorithm for the B targets of ``vectors`` / ``goals``: per target one encoder call (unless
    ``encoded`` holds each target's encoder output already: a scene model encodes the scene once), one scorer
    call at 3 s and at 5 s, one or more at 8 s (:func:`_last_stage`) and one completer call. speed_mps: (B,) current speeds for the speed-scaled NMS radii and the reach;
    velocity_mps: (B, 2) current velocities in the target frames (where an extrapolated 3 s reach is centred;
    None: ``speed_mps`` along the frame's +y axis, the heading);
    ``timer`` (a :class:`~densetnt_rt.timing.StageTimer`) collects the time of each step; ``horizons_s``: the
    model's three goal horizons.

    Targets go through the graphs one at a time, each trimmed to its own polylines and candidates (one padded
    call for all of them is slower on two cores: docs/decisions.md); a call's memory is bounded by one target's.
    ``batched``: every target in one call per graph and stage instead, padded to the largest.
    """
    if encoded is None:
        if vectors is None:
            raise ValueError("decode needs the vectors or their encoder outputs")
        encoded = encode_rows(backend, vectors, timer)
    if batched and len(encoded) > 1:
        return _decode_target(backend, stack_encoded(encoded), goals, speed_mps, cfg, timer, horizons_s, velocity_mps)
    parts = [
        _decode_target(
            backend,
            encoded[b],
            goals.take(b),
            speed_mps[b : b + 1],
            cfg,
            timer,
            horizons_s,
            None if velocity_mps is None else velocity_mps[b : b + 1],
        )
        for b in range(len(encoded))
    ]
    return _concat(parts, goals.points.shape[1])


def _concat(parts: list[Decoded], num_goals: int) -> Decoded:
    """One :class:`Decoded` per target -> the batch's, heatmaps padded with zeros to ``num_goals``."""
    heat = np.zeros((len(parts), num_goals))
    for b, d in enumerate(parts):
        heat[b, : d.heatmap.shape[1]] = d.heatmap[0]
    cat = lambda name: np.concatenate([getattr(d, name) for d in parts])  # noqa: E731
    s3, s5, s8 = (np.concatenate([d.stage_goals[i] for d in parts]) for i in range(3))
    return Decoded(cat("trajectories"), cat("probabilities"), cat("goal_sets"), cat("log_scores"), heat, (s3, s5, s8))


def _decode_target(
    backend: Backend,
    enc: Encoded,
    goals: GoalBatch,
    speed_mps: np.ndarray,
    cfg: DecodeConfig,
    timer,
    horizons_s: tuple[float, ...],
    velocity_mps: np.ndarray | None = None,
) -> Decoded:
    """:func:`decode` of the targets of ``enc`` (one target trimmed to its own polylines and candidates, or a
    padded batch of them)."""
    b, n = len(enc.feats), cfg.goals_per_stage
    h0, h1, _ = horizons_s
    scale = cfg.speed_scale(speed_mps)  # (B,)
    v0 = np.asarray(speed_mps, dtype=np.float64)
    if velocity_mps is None:
        velocity_mps = np.stack([np.zeros_like(v0), v0], axis=-1)  # along the heading, the frame's +y
    vel0 = np.asarray(velocity_mps, dtype=np.float64)[:, None, :]  # (B, 1, 2)
    coarse = None
    if cfg.coarse_stride > 1 and goals.cells is not None:
        coarse = coarse_lattice(goals.cells, goals.mask, cfg.coarse_stride, goals.on_lattice)
    scoring = goals if coarse is None else replace(goals, mask=goals.mask & coarse.scored)

    prefixes, slot = np.zeros((b, 1, NUM_SLOTS, 2)), np.zeros((b, 1, NUM_SLOTS), bool)
    with timer.stage("scorer 3s"):
        st0 = _score_reachable(
            backend, 0, scoring, enc, prefixes, slot, np.zeros((b, 1, 2)), v0[:, None], h0, cfg, vel0
        )
    with timer.stage("nms + ranking"):
        sel0, s0, g0 = _select(st0, n, cfg.nms_radius_m[0] * scale, cfg)  # (B, 1, N), (B, 1, N), (B, 1, N, 2)
    sel0, s0, g0 = sel0[:, 0], s0[:, 0], g0[:, 0]  # (B, N), (B, N), (B, N, 2)

    prefixes = np.zeros((b, n, NUM_SLOTS, 2))
    prefixes[:, :, 0] = g0
    slot = np.zeros((b, n, NUM_SLOTS), bool)
    slot[:, :, 0] = True
    v1 = interval_speed_mps(v0[:, None], 0.0, g0, h0)  # (B, N)
    with timer.stage("scorer 5s"):
        st1 = _score_reachable(backend, 1, scoring, enc, prefixes, slot, g0, v1, h1 - h0, cfg, g0 / h0)
    with timer.stage("nms + ranking"):
        sel1, s1, g1 = _select(st1, n, cfg.nms_radius_m[1] * scale, cfg)  # (B, N, N), (B, N, N, 2)

    last = _last_stage(backend, scoring, enc, g0, g1, s0, s1, v0, cfg, scale, horizons_s, timer)
    sets, chosen_scores, heatmap = last.sets, last.log_scores, last.heatmap
    if coarse is not None:
        sets = _refine_sets(backend, goals, enc, coarse, (sel0, sel1, last.sel), last.chosen, sets, cfg, timer)
        heatmap = coarse.spread(heatmap)
    with timer.stage("completer"):
        f_sets, m_sets = cut_to_goals(enc.feats, enc.pmask, sets.reshape(b, -1, 2), enc.radius_m)
        traj = backend.complete(sets.astype(np.float32), f_sets, m_sets, enc.ctx)  # (B, K, T, 2)
    if cfg.smooth_degree > 0:
        steps = traj.shape[2]
        goal_steps = tuple(int(round(h / horizons_s[2] * steps)) - 1 for h in horizons_s)
        traj = smooth_trajectories(traj, sets, goal_steps, cfg.smooth_degree)
    if cfg.snap_final_to_goal:
        traj = traj.copy()
        traj[:, :, -1] = sets[:, :, 2]
    return Decoded(traj, mode_probabilities(chosen_scores), sets, chosen_scores, heatmap, (sel0, sel1, last.sel))


def _refine_sets(backend, goals: GoalBatch, enc: Encoded, coarse: CoarseLattice, sel, chosen, sets, cfg, timer):
    """The K chosen goal sets (B, K, 3, 2) of a coarse decode with each goal moved to the best candidate of its
    window (:class:`~densetnt_rt.pipeline.coarse.CoarseLattice`) under its own prefix, the set's goals before it
    as refined (then, with ``cfg.refine_radius_m`` > 0, to the probability-weighted mean around it among the
    windows' candidates, as :func:`_goal_points` does): one scorer call per stage over the union of the
    windows. sel: the stages' picks (B, N), (B, N, N), (B, N^2, N) into the grid; chosen (B, K) the sets among
    the N^3. The sets keep their coarse scores."""
    b, k = chosen.shape
    n = sel[0].shape[1]
    bi = np.arange(b)[:, None]
    i, j = chosen // (n * n), (chosen // n) % n
    picks = (sel[0][bi, i], sel[1].reshape(b, n * n)[bi, i * n + j], sel[2].reshape(b, n**3)[bi, chosen])
    out = sets.copy()
    for stage, name in enumerate(("scorer 3s", "scorer 5s", "scorer 8s")):
        win = coarse.window(picks[stage])  # (B, K, W); all -1 for a padding pick
        valid = win >= 0
        keep = np.zeros(goals.mask.shape, bool)
        keep[np.broadcast_to(bi[:, :, None], win.shape)[valid], win[valid]] = True
        sub, index = compact(goals, keep)
        m = 1 if stage == 0 else k  # the 3 s goals share the empty prefix
        prefixes, slot = np.zeros((b, m, NUM_SLOTS, 2)), np.zeros((b, m, NUM_SLOTS), bool)
        if stage:
            prefixes[:, :, :stage], slot[:, :, :stage] = out[:, :, :stage], True
        with timer.stage(name):
            lp = _score(backend, stage, sub, index, enc, prefixes, slot)  # (B, m, G')
        where = np.zeros(goals.mask.shape, np.int64)  # grid index -> position among the scored
        rb, rg = np.nonzero(sub.mask)
        where[rb, index[rb, rg]] = rg
        rows = np.broadcast_to(lp, (b, k, lp.shape[2])) if m == 1 else lp
        vals = np.where(valid, np.take_along_axis(rows, where[bi[:, :, None], np.maximum(win, 0)], axis=2), -np.inf)
        best = np.take_along_axis(win, np.argmax(vals, axis=2)[:, :, None], axis=2)[:, :, 0]  # (B, K) grid
        real = valid[:, :, 0] & (picks[stage] >= 0)
        at = where[bi, np.maximum(best, 0)]  # (B, K) among the scored
        moved = _goal_points(lp, sub.points.astype(np.float64), sub.mask, at[:, None] if m == 1 else at[..., None], cfg)
        out[:, :, stage] = np.where(real[..., None], moved.reshape(b, k, 2), out[:, :, stage])
    return out


@dataclass
class _LastStage:
    """The 8 s stage over the prefixes it scored: sel (B, N^2, N) candidate indices (-1 for prefixes never
    scored), the ranked goal sets (B, K, 3, 2), their log-scores (B, K) and indices (B, K) among the N^3, and the
    8 s heatmap (B, G)."""

    sel: np.ndarray
    sets: np.ndarray
    log_scores: np.ndarray
    chosen: np.ndarray
    heatmap: np.ndarray


# prefixes the 8 s stage scores in its first call; each further call takes twice as many as the one before
FIRST_PREFIXES = 6


def _last_stage(backend, goals: GoalBatch, enc: Encoded, g0, g1, s0, s1, v0, cfg, scale, horizons_s, timer):
    """The 8 s stage, scoring the N^2 prefixes best first and stopping once no set through an unscored prefix
    can enter the top K: a set's joint log-score is s0 + s1 + s2 with s2 <= 0, so s0 + s1 of a prefix bounds
    every set through it. When the K sets the ranking keeps (none suppressed, none filled in) all score above
    the best unscored prefix's bound, scoring the rest would change nothing: the result equals scoring all
    N^2 prefixes. Each prefix is normalised over its own reach and its NMS does not depend on the other rows
    (:func:`_nms`), so which call scores it does not matter (up to float rounding, and the NMS cut's 1.2e-7).
    A batch's targets go through the calls together until each is settled; the settled ones drop out."""
    b, n = g0.shape[:2]
    bound = (s0[:, :, None] + s1).reshape(b, n * n)  # (B, N^2) upper bound of each prefix's sets
    order = np.argsort(-bound, axis=1, kind="stable")
    prefixes_all = np.stack([np.repeat(g0, n, axis=1), g1.reshape(b, n * n, 2)], axis=2)  # (B, N^2, 2 slots, 2)
    sel = np.full((b, n * n, n), -1, dtype=np.int64)
    s2 = np.full((b, n * n, n), -np.inf)
    g2 = np.zeros((b, n * n, n, 2))
    sets, log_scores = np.zeros((b, cfg.k, 3, 2)), np.zeros((b, cfg.k))
    chosen = np.zeros((b, cfg.k), dtype=np.int64)
    heat = _Heat(b, goals.points.shape[1], bound)
    active = np.arange(b)  # the targets whose top K may still change, scored together
    done, size = 0, FIRST_PREFIXES
    while True:
        rows = order[active, done : done + size]  # (A, c) prefixes of this call, the same ranks for every target
        prefixes = np.take_along_axis(prefixes_all[active], rows[:, :, None, None], axis=1)  # (A, c, 2, 2)
        sub, sub_enc = (goals, enc) if len(active) == b else (goals.subset(active), enc.subset(active))
        st = _score_prefixes(backend, sub, sub_enc, prefixes, v0[active], cfg, horizons_s, timer)
        with timer.stage("nms + ranking"):
            ai = active[:, None]
            radius = cfg.nms_radius_m[2] * scale[active, None]
            sel[ai, rows], s2[ai, rows], g2[ai, rows] = _select(st, n, radius, cfg)
            heat.add(st, rows, active)
            done += rows.shape[1]
            ranked = _rank(
                g0[active],
                g1[active],
                g2[active].reshape(-1, n**3, 2),
                s0[active],
                s1[active],
                s2[active],
                cfg,
                scale[active],
            )
            sets[active], log_scores[active], kept, chosen[active] = ranked
            if done >= n * n:
                break
            still = ~_settled(kept, ranked[1], bound[active, order[active, done]])
            if not still.any():
                break
            active = active[still]
        size *= 2
    return _LastStage(sel, sets, log_scores, chosen, heat.result())


def _score_prefixes(backend, goals: GoalBatch, enc: Encoded, prefixes, v0, cfg, horizons_s, timer) -> _Stage:
    """One 8 s scorer call for the prefixes (B, c, 2 slots, 2): 3 s and 5 s goals, reach from the 5 s goal."""
    h0, h1, h2 = horizons_s
    v2 = interval_speed_mps(v0[:, None], prefixes[:, :, 0], prefixes[:, :, 1], h1 - h0)  # (B, c)
    slot = np.ones(prefixes.shape[:3], bool)
    with timer.stage("scorer 8s"):
        vel = (prefixes[:, :, 1] - prefixes[:, :, 0]) / (h1 - h0)  # (B, c, 2) the prefix's last interval
        return _score_reachable(backend, 2, goals, enc, prefixes, slot, prefixes[:, :, 1], v2, h2 - h1, cfg, vel)


# s2 is a log of a probability mass <= 1, up to float rounding: the bound allows for that much above 0
BOUND_SLACK = 1e-5


def _settled(kept: np.ndarray, log_scores: np.ndarray, next_bound: np.ndarray) -> np.ndarray:
    """(B,) bool: the ranking kept its K sets without filling any in (``kept`` (B,) sets kept before filling,
    from :func:`~densetnt_rt.pipeline.ranking.top_k_sets`) and all of them (``log_scores`` (B, K)) beat
    ``next_bound`` (B,)."""
    beat = (log_scores > (next_bound + BOUND_SLACK)[:, None]).all(axis=1)
    return beat & (kept == log_scores.shape[1])


class _Heat:
    """The 8 s heatmap over the scored prefixes: sum of p(prefix) * p(goal | prefix) over them, p(prefix)
    normalised over the scored ones (bound (B, N^2): each prefix's log-probability s0 + s1)."""

    def __init__(self, b: int, num_goals: int, bound: np.ndarray) -> None:
        self.bound, self.top = bound, bound.max(axis=1, keepdims=True)
        self.sum, self.weight = np.zeros((b, num_goals)), np.zeros((b, 1))

    def add(self, st: _Stage, rows: np.ndarray, targets: np.ndarray) -> None:
        """The scored rows (A, c) of the targets ``targets`` (A,) int64."""
        w = np.exp(np.take_along_axis(self.bound[targets], rows, axis=1) - self.top[targets])  # (A, c)
        p = np.where(st.rows, np.exp(st.log_probs.astype(np.float64)), 0.0)  # (A, c, G')
        self.sum[targets] += st.to_grid((w[:, :, None] * p).sum(axis=1), self.sum.shape[1], 0.0)
        self.weight[targets] += w.sum(axis=1, keepdims=True)

    def result(self) -> np.ndarray:
        return self.sum / np.maximum(self.weight, 1e-300)


def _select(st: _Stage, n: int, radius: np.ndarray, cfg: DecodeConfig):
    """NMS of every row of a stage: -> indices into the full grid (B, M, n), scores (B, M, n), goals (B, M, n, 2).
    radius: (B,) or (B, M) metres."""
    pts = st.goals.points.astype(np.float64)
    sel, score = _nms(st.log_probs, pts, st.rows, n, radius, cfg)  # (B, M, n) into the scored candidates
    goal = _goal_points(st.log_probs, pts, st.rows, sel, cfg)
    b, m, _ = sel.shape
    full = np.take_along_axis(st.index, sel.reshape(b, m * n), axis=1).reshape(b, m, n)
    return full, score, goal


def _rank(g0, g1, g2, s0, s1, s2, cfg: DecodeConfig, scale):
    """The best K of the N^3 goal sets: (B, K, 3, 2) goal sets, (B, K) joint log-scores, (B,) the sets kept before
    any was filled in and (B, K) their indices among the N^3. g0 (B, N, 2), g1 (B, N, N, 2), g2 (B, N^3, 2): the
    goals of each stage."""
    b, n = g0.shape[:2]
    joint = joint_log_scores(s0, s1, s2.reshape(b, n, n, n)).reshape(b, n**3)
    chosen, log_scores, kept = top_k_sets(joint, g2, cfg.k, cfg.set_nms_radius_m * scale, with_kept=True)
    i, j = chosen // (n * n), (chosen // n) % n
    sets = np.stack(
        [
            np.take_along_axis(g0, i[..., None], axis=1),
            g1.reshape(b, n * n, 2)[np.arange(b)[:, None], i * n + j],
            np.take_along_axis(g2, chosen[..., None], axis=1),
        ],
        axis=2,
    )  # (B, K, 3, 2)
    return sets, log_scores, kept, chosen


def _nms(lp: np.ndarray, pts: np.ndarray, rows_mask: np.ndarray, n: int, radius: np.ndarray, cfg: DecodeConfig):
    """NMS for every (target, prefix) row: lp (B, M, G), rows_mask (B, M, G) each row's candidates, radius (B,)
    or (B, M) -> idx (B, M, n), scores (B, M, n). Target by target, over its own candidates only (the batch pads
    every target to the largest count), its M rows first cut to their relevant candidates
    (:func:`~densetnt_rt.pipeline.nms.keep_relevant`); a row that ran out of free candidates among them is redone
    on all of its own, so every row's picks are those of NMS on its candidates alone, whichever rows share the
    call (the cut's width depends on them)."""
    b, m, _ = lp.shape
    idx = np.zeros((b, m, n), dtype=np.int64)
    score = np.full((b, m, n), -np.inf)
    radius = np.broadcast_to(np.asarray(radius, dtype=np.float64).reshape(b, -1), (b, m))
    for t, g in enumerate(_real_counts(np.any(rows_mask, axis=1))):
        rows_lp, rows_in = lp[t, :, :g], rows_mask[t, :, :g]
        points = pts[t, None, :g]  # (1, g, 2): shared by the M rows
        keep = keep_relevant(rows_lp, rows_in, n)
        if keep is None:  # every candidate matters (the usual case for a trained model's 5 s and 8 s rows)
            idx[t], score[t] = nms_goals(rows_lp, points, rows_in, n, radius[t], cfg.goal_score)
            continue
        r = np.arange(m)[:, None]
        cut = (rows_lp[r, keep], np.take(points[0], keep, axis=0), rows_in[r, keep], n, radius[t], cfg.goal_score)
        i, score[t], redo = nms_goals(*cut, with_ran_out=True)  # redo (M,): the cut was too narrow for the row
        idx[t] = np.take_along_axis(keep, i, axis=1)
        if redo.any():
            idx[t, redo], score[t, redo] = nms_goals(
                rows_lp[redo], points, rows_in[redo], n, radius[t][redo], cfg.goal_score
            )
    return idx, score


def _real_counts(mask: np.ndarray) -> np.ndarray:
    """(B,) int64 index after the last real candidate of each target (at least 1): its width without padding."""
    last = mask.shape[1] - np.argmax(mask[:, ::-1], axis=1)
    return np.maximum(np.where(mask.any(1), last, 0), 1)


def _goal_points(lp: np.ndarray, pts: np.ndarray, mask: np.ndarray, sel: np.ndarray, cfg: DecodeConfig) -> np.ndarray:
    """(B, M, n, 2) positions of the goals ``sel`` (B, M, n) picked from rows lp (B, M, G): the candidates
    themselves, or their probability-weighted neighbourhoods within ``cfg.refine_radius_m``."""
    b, m, n = sel.shape
    if cfg.refine_radius_m <= 0:
        return np.take_along_axis(pts, sel.reshape(b, m * n)[..., None], axis=1).reshape(b, m, n, 2)
    return refine_goals(lp, pts, mask, sel, cfg.refine_radius_m)
