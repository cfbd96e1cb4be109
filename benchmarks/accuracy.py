"""Accuracy of a model pack against kinematic baselines, on every real set of :mod:`densetnt.realdata` and on a
seeded synthetic test split, all scored by the runtime's metrics.

    python benchmarks/accuracy.py [--model PACK] [--previous PACK] [--sparse PACK] [--synth-scenes 1000]
                                  [--max-scenes N] [--stream N] [--out DIR]

Real sets (REAL_SETS; the tune half of waymo_gd is never scored here):

- Waymo sets (``waymo``, ``waymo_gd_report``): every tracks_to_predict target of every agent type with a valid
  future step, pooled, at 3/5/8 s with the Waymo metrics (minADE, minFDE, the Waymo speed-scaled miss rate, mAP).
- ``av2``: every vehicle, pedestrian and cyclist track with a valid current state and all 60 future steps valid
  (not only the focal track; a track that several scenes of one log window repeat counted once), at 3 s and 6 s:
  minADE, minFDE and miss rate at 2 m (Argoverse 2 metrics on the first 30 and all 60 steps, K = 6). The
  focal-track row (targets[0] of each scene, 6 s, with brier-minFDE) is kept too.

Per set and predictor (pack, constant velocity, K = 6 CV fan): minFDE and miss rate per horizon, the mode spread
(mean over targets of the mean pairwise distance between the K endpoints at the last horizon) and the median over
targets of the RMS jerk (m/s^3, third differences at 10 Hz of the current position and the top-probability
trajectory up to the last horizon; targets whose whole future is valid), beside the same jerk of the true
future. Then the pack/fan minFDE ratio per horizon against the bar (<= 0.75 at every horizon, and a lower miss
rate at every horizon), and the pack's goal coverage: the share of targets whose true position at each horizon is
within 1 m / 2 m of one of its dense goal candidates. Synthetic test split: scenes from seed 200000 on (never
used for training, which uses seeds below 100000, nor for validation, 100000-199999), per agent type.
``--stream N`` scores the pack a second time on the real sets as a tracker's stream would run it
(``pack, streamed``: each scene's N earlier steps streamed first, :class:`densetnt_rt.evaluation.StreamReplay`);
for bundles without the map stream it equals the pack.
With ``--previous``, the pack against it target by target: per set and horizon the ratio of the two minFDE means
with its 95 % interval from resampling whole scenes (:func:`densetnt_rt.metrics.paired_ratio`), so that a gap on
a set of a dozen scenes can be told from one target's miss.
Writes accuracy.json and accuracy.md to --out and prints the tables; progress on stderr.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
from common import ROOT, WAYMO_KEYS, WAYMO_STEPS, real_sets, synth_test_scenes, table

from densetnt.realdata import REAL_SETS
from densetnt.synth.config import TEST_SEED
from densetnt.train.config import AGENT_TYPES
from densetnt_rt.baselines import BaselinePredictor
from densetnt_rt.evaluation import AV2_STEPS, StreamReplay, evaluate_predictor
from densetnt_rt.metrics import (
    COVERAGE_RADII_M,
    MIN_SCENES,
    PairedRatio,
    argoverse_metrics,
    endpoint_spread_m,
    goal_coverage,
    paired_ratio,
    rms_jerk_mps3,
    waymo_min_fde,
)
from densetnt_rt.predictor import Predictor, TargetPrediction
from densetnt_rt.progress import Progress
from densetnt_rt.scene import Scene
from densetnt_rt.scene.model import VALID

PACK, CV, FAN = "DenseTNT pack", "constant velocity", "CV fan (K=6)"
DT_S = 0.1
WAYMO_HORIZONS_S = (3, 5, 8)
AV2_HORIZONS_S = (3, 6)
MINFDE_BAR = 0.75  # pack minFDE <= 0.75 x the fan's at every horizon
FOCAL_KEYS = ("minADE", "minFDE", "MR@2m", "brier-minFDE", "n")
SET_NOTES = {
    "waymo": "Waymo Open Motion fixtures; tracks_to_predict, all types pooled; Waymo miss rate",
    "waymo_gd_report": "GPUDrive/Nocturne Waymo scenes, report half; tracks_to_predict, all types pooled; "
    "Waymo miss rate",
    "av2": "Argoverse 2; every distinct vehicle/pedestrian/cyclist track with a full 6 s future; miss rate at 2 m",
}


@dataclass(frozen=True)
class Scored:
    """One target's prediction with its truth: now_xy (2,) current position; gt (T, 2) future positions and
    valid (T,) bool, T the steps scored (80 Waymo, 60 Argoverse); scene: its scene's id; focal: the Argoverse
    scene's focal track."""

    pred: TargetPrediction
    now_xy: np.ndarray
    gt: np.ndarray
    valid: np.ndarray
    scene: str = ""
    focal: bool = False


def truth(scene: Scene, tid: str, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(2,) current position, (steps, 2) future positions and (steps,) validity (missing steps invalid)."""
    c = scene.current_index
    st = scene.track(tid).states
    fut = np.zeros((steps, st.shape[1]))
    part = st[c + 1 : c + 1 + steps]
    fut[: len(part)] = part
    return st[c, :2].copy(), fut[:, :2], fut[:, VALID] > 0.5


class Recorder:
    """A predictor that keeps every prediction it makes with its truth, so the metrics of evaluate_predictor
    and this benchmark's statistics come from one prediction pass."""

    def __init__(self, predictor, steps: int) -> None:
        self.predictor, self.steps, self.scored = predictor, steps, []

    def predict(self, scene: Scene, name: str = "<scene>") -> list[TargetPrediction]:
        preds = self.predictor.predict(scene, name)
        for p in preds:
            self.scored.append(Scored(p, *truth(scene, p.track_id, self.steps), scene=scene.scenario_id))
        return preds


def av2_targets(scene: Scene) -> tuple[str, ...]:
    """Tracks of a scored type with a valid current state and all AV2_STEPS future steps valid."""
    c = scene.current_index
    return tuple(
        t.id
        for t in scene.tracks
        if t.type in AGENT_TYPES
        and len(t.states) > c + AV2_STEPS
        and t.states[c : c + 1 + AV2_STEPS, VALID].min() > 0.5
    )


def score_waymo(predictor, scenes: list[Scene], label: str) -> tuple[dict, list[Scored]]:
    """Waymo metrics row (every target of every type, pooled) and the scored targets."""
    rec = Recorder(predictor, WAYMO_STEPS)
    todo = Progress(scenes, label, unit="scenes")
    rows = evaluate_predictor(rec, todo, AGENT_TYPES, WAYMO_STEPS, overall="samples")[0]
    return rows.get("all", {}), rec.scored


def track_key(scene: Scene, tid: str) -> tuple[str, int, bytes]:
    """Identity of a track's data: scenes that repeat one window (the av2_sensor scenes are one log window with a
    different focal track each) give the same key, so the track is scored once."""
    return tid, scene.current_index, scene.track(tid).states.tobytes()


def score_av2(predictor, scenes: list[Scene], label: str) -> tuple[dict, list[Scored]]:
    """Argoverse 2 metrics at 3 s and 6 s over every distinct track av2_targets picks (each scored once, marked
    focal when it is some scene's targets[0]), and the scored targets."""
    rec, keys, focal = Recorder(predictor, AV2_STEPS), {}, set()  # keys: an ordered set, one per scored target
    for scene in Progress(scenes, label, unit="scenes"):
        focal.add(track_key(scene, scene.targets[0]))
        ids = tuple(t for t in av2_targets(scene) if track_key(scene, t) not in keys)
        if ids:
            rec.predict(replace(scene, targets=ids), scene.scenario_id)
            keys |= dict.fromkeys(track_key(scene, t) for t in ids)
    scored = [replace(s, focal=k in focal) for s, k in zip(rec.scored, keys)]
    row = {}
    for h in AV2_HORIZONS_S:
        m = np.array([av2_metrics(s, round(h / DT_S)) for s in scored]).reshape(-1, 4)
        row |= {f"minADE@{h}s": m[:, 0].mean(), f"minFDE@{h}s": m[:, 1].mean(), f"MR@{h}s": m[:, 2].mean()}
    return row, scored


def av2_metrics(s: Scored, steps: int) -> tuple[float, float, float, float]:
    """(minADE, minFDE, miss at 2 m, brier-minFDE) of one target over its first ``steps`` future steps."""
    r = argoverse_metrics(s.pred.trajectories[:, :steps], s.pred.probabilities, s.gt[:steps], k=6)
    return r.min_ade, r.min_fde, r.miss, r.brier_min_fde


def focal_row(scored: list[Scored]) -> dict:
    """The old Argoverse table: mean 6 s metrics over the focal tracks, with each track's minFDE."""
    focal = [s for s in scored if s.focal]
    m = np.array([av2_metrics(s, AV2_STEPS) for s in focal]).reshape(-1, 4)
    return {
        "minADE": m[:, 0].mean(),
        "minFDE": m[:, 1].mean(),
        "MR@2m": m[:, 2].mean(),
        "brier-minFDE": m[:, 3].mean(),
        "n": len(focal),
        "per_track": [(s.pred.track_id, round(float(r), 3)) for s, r in zip(focal, m[:, 1])],
    }


def horizon_steps(horizons_s) -> list[int]:
    return [round(h / DT_S) - 1 for h in horizons_s]


def spread_jerk(scored: list[Scored], last_step: int) -> dict:
    """Mean endpoint spread (m) at ``last_step`` and median RMS jerk (m/s^3) of the top mode and of the truth over
    the targets whose future up to ``last_step`` is all valid."""
    spread = [endpoint_spread_m(s.pred.trajectories[:, last_step]) for s in scored]
    full = [s for s in scored if s.valid[: last_step + 1].all()]
    jerk = [rms_jerk_mps3(path_from_now(s, top_mode(s.pred)[: last_step + 1]), DT_S) for s in full]
    jerk_true = [rms_jerk_mps3(path_from_now(s, s.gt[: last_step + 1]), DT_S) for s in full]
    return {
        "spread_m": float(np.mean(spread)) if spread else float("nan"),
        "jerk_mps3": float(np.median(jerk)) if jerk else float("nan"),
        "true_jerk_mps3": float(np.median(jerk_true)) if jerk_true else float("nan"),
        "n_jerk": len(full),
    }


def top_mode(pred: TargetPrediction) -> np.ndarray:
    return pred.trajectories[int(np.argmax(pred.probabilities))]


def path_from_now(s: Scored, future_xy: np.ndarray) -> np.ndarray:
    return np.concatenate([s.now_xy[None], future_xy])


def counts(scored: list[Scored], horizons_s) -> dict:
    """Targets whose truth is valid at each horizon."""
    return {f"n@{h}s": int(sum(s.valid[k] for s in scored)) for h, k in zip(horizons_s, horizon_steps(horizons_s))}


def coverage(scored: list[Scored], horizons_s) -> dict:
    """Share of targets whose true position at each horizon is within each radius of a goal candidate."""
    out = {}
    for h, k in zip(horizons_s, horizon_steps(horizons_s)):
        hits = np.array([goal_coverage(s.pred.candidates, s.gt[k][None])[0] for s in scored if s.valid[k]])
        hits = hits.reshape(-1, len(COVERAGE_RADII_M))
        for j, r in enumerate(COVERAGE_RADII_M):
            out[f"{r:g}m@{h}s"] = float(hits[:, j].mean()) if len(hits) else float("nan")
        out[f"n@{h}s"] = len(hits)
    return out


def bar_check(rows: dict, horizons_s) -> dict:
    """Pack/fan minFDE ratio per horizon, whether each is <= MINFDE_BAR and whether the pack misses less."""
    pack, fan = rows[PACK], rows[FAN]
    ratio = {f"{h}s": pack[f"minFDE@{h}s"] / fan[f"minFDE@{h}s"] for h in horizons_s}
    return {
        "minFDE_ratio": ratio,
        "ratio_bar": all(r <= MINFDE_BAR for r in ratio.values()),
        "lower_MR": all(pack[f"MR@{h}s"] < fan[f"MR@{h}s"] for h in horizons_s),
    }


def score_set(name: str, scenes: list[Scene], predictors: dict) -> dict:
    """Every figure of one real set."""
    is_av2 = name == "av2"
    horizons = AV2_HORIZONS_S if is_av2 else WAYMO_HORIZONS_S
    score = score_av2 if is_av2 else score_waymo
    out: dict = {"scenes": len(scenes), "horizons_s": list(horizons), "predictors": {}}
    kept = {}
    for pname, p in predictors.items():
        row, scored = score(p, scenes, f"{name} {pname}")
        row |= counts(scored, horizons) | spread_jerk(scored, horizon_steps(horizons)[-1])
        out["predictors"][pname] = row
        kept[pname] = scored
        if pname == PACK:
            out["coverage"] = coverage(scored, horizons)
        if is_av2:
            out.setdefault("focal", {})[pname] = focal_row(scored)
    out["bar"] = bar_check(out["predictors"], horizons)
    if PREVIOUS in kept:
        out["paired"] = paired_rows(kept[PACK], kept[PREVIOUS], horizons, argoverse=is_av2)
    return out


def target_fde(s: Scored, horizon_s: float, argoverse: bool) -> float:
    """One target's minFDE at a horizon as its set's row scores it (NaN where the truth is missing there)."""
    if argoverse:
        return av2_metrics(s, round(horizon_s / DT_S))[1]
    k = horizon_steps([horizon_s])[0]
    return waymo_min_fde(s.pred.trajectories[:, : len(s.gt)], s.gt, s.valid, k)


def paired_rows(pack: list[Scored], previous: list[Scored], horizons_s, argoverse: bool = False) -> dict:
    """Per horizon, the pack's minFDE over the previous pack's on the same targets (matched by scene and track),
    with the scene-bootstrap interval of :func:`densetnt_rt.metrics.paired_ratio`."""
    before = {(s.scene, s.pred.track_id): s for s in previous}
    pairs = [(s, before[(s.scene, s.pred.track_id)]) for s in pack]
    if len(pairs) != len(previous):
        raise ValueError(f"paired_rows: the packs scored different targets ({len(pack)} and {len(previous)})")
    scenes = np.array([s.scene for s, _ in pairs])
    out = {}
    for h in horizons_s:
        a = np.array([target_fde(s, h, argoverse) for s, _ in pairs])
        b = np.array([target_fde(p, h, argoverse) for _, p in pairs])
        out[f"minFDE@{h}s"] = asdict(paired_ratio(a, b, scenes))
    return out


PREVIOUS = "previous pack"
STREAMED = "pack, streamed"


def synth_rows(predictor, agent: str, n: int) -> tuple[dict[str, float], list[Scored]]:
    """The split's metrics row for one agent type and its scored targets."""
    scenes = Progress(synth_test_scenes(agent, n), f"synthetic {agent}", total=n, unit="scenes")
    rec = Recorder(predictor, WAYMO_STEPS)
    return evaluate_predictor(rec, scenes, [agent], WAYMO_STEPS)[0].get(agent, {}), rec.scored


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=None, help="pack or bundle (default: the pack installed in the runtime)")
    ap.add_argument("--previous", default=None, help="another pack scored beside it on every set (before/after)")
    ap.add_argument("--sparse", default=None, help="a sparse-goal (TNT) pack to compare on the synthetic split")
    ap.add_argument("--synth-scenes", type=int, default=1000, help="scenes per agent type (0 skips the split)")
    ap.add_argument("--max-scenes", type=int, default=None, help="only the first N scenes of each real set (checks)")
    ap.add_argument("--stream", type=int, default=0, help="also score the pack streamed over N earlier steps")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "accuracy")
    return ap.parse_args(argv)


def main(argv=None) -> None:
    args = parse_args(argv)
    start = time.perf_counter()
    predictors = {
        PACK: Predictor.load(args.model),
        CV: BaselinePredictor("constant_velocity"),
        FAN: BaselinePredictor("cv_fan"),
    }
    if args.previous:
        predictors[PREVIOUS] = Predictor.load(args.previous)
    real = dict(predictors)  # and the pack streamed: real sets only (a synthetic scene's stream is not the split)
    if args.stream > 0:
        real[STREAMED] = StreamReplay(predictors[PACK], args.stream)
    result: dict = {"model": str(args.model or "installed pack"), "real": {}, "synthetic": {}}
    for name, scenes in real_sets(REAL_SETS, args.max_scenes).items():
        result["real"][name] = score_set(name, scenes, real)
        if "paired" in result["real"][name]:
            result.setdefault("paired", {})[name] = result["real"][name].pop("paired")
    if args.sparse:
        predictors["sparse TNT"] = Predictor.load(args.sparse)
    if args.synth_scenes > 0:
        for agent in AGENT_TYPES:
            rows = {n: synth_rows(p, agent, args.synth_scenes) for n, p in predictors.items()}
            result["synthetic"][agent] = {n: row for n, (row, _) in rows.items()}
            if PREVIOUS in rows:
                pair = paired_rows(rows[PACK][1], rows[PREVIOUS][1], WAYMO_HORIZONS_S)
                result.setdefault("paired", {})[f"synthetic {agent}"] = pair
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "accuracy.json").write_text(json.dumps(result, indent=1, default=float))
    md = render(result, args)
    (args.out / "accuracy.md").write_text(md + "\n")
    print(md)
    print(f"done in {time.perf_counter() - start:.0f} s")


def render(result: dict, args) -> str:
    out = [f"## Real recorded scenes (model: {result['model']})", ""]
    for name, r in result["real"].items():
        out += render_set(name, r)
    if result["synthetic"]:
        out += [
            f"## Synthetic test split ({args.synth_scenes} scenes per agent type, seeds from {TEST_SEED})",
            "",
        ]
        for agent, by_pred in result["synthetic"].items():
            out += [f"{agent}:", "", *table(by_pred, WAYMO_KEYS), ""]
    if result.get("paired"):
        out += render_paired(result["paired"])
    return "\n".join(out).rstrip()


def render_paired(paired: dict) -> list[str]:
    """The pack against the previous pack, set by set and horizon by horizon."""
    out = [
        "## The pack against the previous pack (same targets)",
        "",
        "minFDE of the pack / of the previous pack; the interval resamples whole scenes (4000 rounds, 95 %); "
        f"worse / better: the whole interval above / below 1; no verdict from fewer than {MIN_SCENES} scenes "
        "(Argoverse 2 tracks count in the scene that first scores them: its scenes repeat a few log windows).",
        "",
        "| set | horizon | targets (scenes) | pack | previous | ratio | 95 % interval | verdict |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, by_h in paired.items():
        for key, r in by_h.items():
            out.append(
                f"| {name} | {key.split('@')[1]} | {r['n']} ({r['scenes']}) | {r['mean_a']:.3f} | {r['mean_b']:.3f} "
                f"| {r['ratio']:.3f} | {r['low']:.3f}-{r['high']:.3f} | {PairedRatio(**r).verdict()} |"
            )
    return out + [""]


def render_set(name: str, r: dict) -> list[str]:
    hs = r["horizons_s"]
    last = f"{hs[-1]}s"
    keys = [k for h in hs for k in (f"minFDE@{h}s", f"MR@{h}s")] + [f"spread@{last}", "jerk", "n"]
    rows = {
        p: {**v, f"spread@{last}": v["spread_m"], "jerk": v["jerk_mps3"], "n": n_text(v, hs)}
        for p, v in r["predictors"].items()
    }
    pack = r["predictors"][PACK]
    rows["ground truth"] = {"jerk": pack["true_jerk_mps3"], "n": f"{pack['n_jerk']} (jerk)"}
    b = r["bar"]
    ratios = ", ".join(f"{h} {v:.3f}" for h, v in b["minFDE_ratio"].items())
    out = [
        f"### {name}: {r['scenes']} scenes ({SET_NOTES.get(name, '')})",
        "",
        *table(rows, keys, missing=""),
        "",
        f"pack/fan minFDE: {ratios}; <= {MINFDE_BAR} at every horizon: {yes(b['ratio_bar'])}; "
        f"lower miss rate at every horizon: {yes(b['lower_MR'])}",
        "",
        "Goal coverage of the pack (true position within r of a dense goal candidate):",
        "",
    ]
    cov = r["coverage"]
    out += table(
        {f"{h}s": {"1 m": cov[f"1m@{h}s"], "2 m": cov[f"2m@{h}s"], "n": cov[f"n@{h}s"]} for h in hs},
        ("1 m", "2 m", "n"),
        first="horizon",
    )
    if "focal" in r:
        out += ["", "Focal tracks only (targets[0] of each scene), 6 s, K = 6:", "", *table(r["focal"], FOCAL_KEYS)]
    return out + [""]


def n_text(row: dict, horizons_s) -> str:
    """Targets scored per horizon, one number when every horizon has the same."""
    n = [row[f"n@{h}s"] for h in horizons_s]
    return str(n[0]) if len(set(n)) == 1 else "/".join(map(str, n))


def yes(flag: bool) -> str:
    return "yes" if flag else "no"


if __name__ == "__main__":
    main()
