"""What each departure from the DenseTNT paper buys: the pack as shipped against the same pack with one departure
switched back to the paper's version at a time, on the held-out real sets, scored like benchmarks/accuracy.py.

    python benchmarks/departures.py [--model PACK] [--max-scenes N] [--out DIR]

Variants (docs/real-roads.md says what each departure is and why):

- ``as shipped``: the pack's own configs.
- ``map goals only``: no kinematic envelope (``goals.envelope_horizon_s = 0``): dense candidates on the map, as in
  the paper.
- ``paper's submap``: the 80 m circle around (0, 30 m) for every target (``vectoriser.submap_horizon_s = 0``).
- ``completer output``: the completer's trajectories as they come (``decode.smooth_degree = 0``).
- ``paper-scale NMS``: the goal NMS radii of the synthetic-validation recipe (2.5 / 4.5 / 7.5 m at 3 / 5 / 8 s,
  speed-scaled) instead of the real-road radii.
- ``each target encoded alone``: a scene model encodes each target's own submap (as in training) instead of the
  union of the scene's submaps once (``Predictor.share_scene``); the two differ only in the context the global
  graph gives polylines near a submap's edge.

The switches act at inference only: the weights are the shipped ones (trained with every departure on), so a
row says what removing the departure from the deployed predictor costs, not what a model trained without it
would score. Per set and variant: minFDE and miss rate per horizon and the goal coverage at 2 m of the last
horizon. Writes departures.json and departures.md to --out and prints the table; progress on stderr.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from accuracy import AV2_HORIZONS_S, WAYMO_HORIZONS_S, coverage, score_av2, score_waymo
from common import ROOT, real_sets, table

from densetnt.realdata import REAL_SETS
from densetnt_rt.predictor import Predictor

VARIANTS: dict[str, dict[str, dict]] = {
    "as shipped": {},
    "map goals only (paper)": {"goals": {"envelope_horizon_s": 0.0}},
    "paper's submap (80 m circle)": {"vectoriser": {"submap_horizon_s": 0.0}},
    "completer output (no smoothing)": {"decode": {"smooth_degree": 0}},
    "paper-scale NMS (2.5 / 4.5 / 7.5 m)": {"decode": {"nms_radius_m": (2.5, 4.5, 7.5)}},
    "each target encoded alone (as trained)": {"predictor": {"share_scene": False}},
}


def variant(pack: str | None, switches: dict[str, dict]) -> Predictor:
    """The pack with ``switches`` ({"goals" | "vectoriser" | "decode": {field: value}}) applied to every bundle
    (and ``"predictor"``: attributes of the Predictor itself)."""
    switches = dict(switches)
    predictor = Predictor.load(pack)
    for name, value in switches.pop("predictor", {}).items():
        setattr(predictor, name, value)
    for agent, spec in predictor.models.items():
        predictor.models[agent] = replace(
            spec, **{part: replace(getattr(spec, part), **kw) for part, kw in switches.items()}
        )
    return predictor


def score(name: str, scenes: list, predictor: Predictor, label: str) -> dict:
    horizons = AV2_HORIZONS_S if name == "av2" else WAYMO_HORIZONS_S
    row, scored = (score_av2 if name == "av2" else score_waymo)(predictor, scenes, label)
    cov = coverage(scored, horizons)
    out = {k: row[f"{k}"] for h in horizons for k in (f"minFDE@{h}s", f"MR@{h}s")}
    return out | {f"coverage 2 m@{horizons[-1]}s": cov[f"2m@{horizons[-1]}s"], "n": len(scored)}


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=None, help="pack or bundle (default: the pack installed in the runtime)")
    ap.add_argument("--max-scenes", type=int, default=None, help="only the first N scenes of each real set")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "departures")
    return ap.parse_args(argv)


def main(argv=None) -> None:
    args = parse_args(argv)
    start = time.perf_counter()
    result: dict = {"model": str(args.model or "installed pack"), "sets": {}}
    for name, scenes in real_sets(REAL_SETS, args.max_scenes).items():
        result["sets"][name] = {
            v: score(name, scenes, variant(args.model, sw), f"{name} {v}") for v, sw in VARIANTS.items()
        }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "departures.json").write_text(json.dumps(result, indent=1, default=float))
    lines = [f"## Departures from the paper, switched off one at a time (model: {result['model']})", ""]
    for name, rows in result["sets"].items():
        keys = list(next(iter(rows.values())))
        lines += [f"### {name}", "", *table(rows, keys, first="variant"), ""]
    md = "\n".join(lines).rstrip()
    (args.out / "departures.md").write_text(md + "\n")
    print(md)
    print(f"done in {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
