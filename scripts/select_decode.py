"""Choose the vehicle bundle's goal NMS radii for real roads by the rule of docs/real-roads.md (section 6).

    python scripts/select_decode.py PACK --previous PREV_PACK [--synth-scenes 150] [--out DIR]

Every candidate (NMS radii x goal-set suppression radius) decodes the waymo_gd *tune* half (all
tracks_to_predict targets; pedestrians and cyclists use their own bundles, unchanged) and the synthetic validation
split (vehicle scenes from seed 100000). Admissible: miss rate below the K = 6 constant-velocity fan's at every
horizon on the tune half, and no synthetic minFDE or miss rate more than 3 % worse than PREV_PACK's with its own
decoding. Chosen: the lowest mean pack/fan minFDE ratio over 3 / 5 / 8 s on the tune half. The report half and
the other real sets are never read. Writes selection.json (every candidate's figures) and prints the table.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from accuracy import score_waymo  # noqa: E402

from densetnt.realdata import TUNE_SET, read_real_set  # noqa: E402
from densetnt.synth import VAL_SEED, generate_scene  # noqa: E402
from densetnt_rt.baselines import BaselinePredictor  # noqa: E402
from densetnt_rt.evaluation import evaluate_predictor  # noqa: E402
from densetnt_rt.predictor import Predictor  # noqa: E402

HORIZONS_S = (3, 5, 8)
RADII_M = (
    (2.5, 4.5, 7.5),
    (4.0, 7.0, 11.0),
    (4.0, 10.0, 17.0),
    (5.0, 9.0, 14.0),
    (5.0, 11.0, 17.0),
    (6.0, 11.0, 17.0),
    (6.0, 12.0, 20.0),
)
SET_RADII_M = (3.0, 5.0)
SYNTH_SLACK = 1.03  # synthetic minFDE / MR at most 3 % worse than the previous pack's


def with_radii(pack: str, radii, set_radius: float) -> Predictor:
    p = Predictor.load(pack)
    spec = p.models["vehicle"]
    p.models["vehicle"] = replace(spec, decode=replace(spec.decode, nms_radius_m=radii, set_nms_radius_m=set_radius))
    return p


def figures(row: dict) -> dict:
    return {k: float(row[k]) for h in HORIZONS_S for k in (f"minFDE@{h}s", f"MR@{h}s")}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pack")
    ap.add_argument("--previous", required=True, help="the pack whose synthetic figures bound the choice")
    ap.add_argument("--synth-scenes", type=int, default=150)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "decode_selection")
    args = ap.parse_args(argv)
    real = read_real_set(TUNE_SET)
    synth = [generate_scene(VAL_SEED + i, target_type="vehicle") for i in range(args.synth_scenes)]
    fan = figures(score_waymo(BaselinePredictor("cv_fan"), real, "tune half: CV fan")[0])
    prev = figures(evaluate_predictor(Predictor.load(args.previous), synth, ["vehicle"], 80)[0]["vehicle"])
    rows = []
    for radii, set_radius in itertools.product(RADII_M, SET_RADII_M):
        p = with_radii(args.pack, radii, set_radius)
        r = figures(score_waymo(p, real, f"tune half: {radii} / {set_radius}")[0])
        s = figures(evaluate_predictor(p, synth, ["vehicle"], 80)[0]["vehicle"])
        rows.append(
            {
                "nms_radius_m": list(radii),
                "set_nms_radius_m": set_radius,
                "real": r,
                "synthetic": s,
                "ratio": sum(r[f"minFDE@{h}s"] / fan[f"minFDE@{h}s"] for h in HORIZONS_S) / len(HORIZONS_S),
                "lower_MR": all(r[f"MR@{h}s"] < fan[f"MR@{h}s"] for h in HORIZONS_S),
                "synth_worst": max(s[k] / prev[k] for k in s),
            }
        )
        x = rows[-1]
        print(
            f"{radii} set {set_radius}: ratio {x['ratio']:.3f}, lower MR {x['lower_MR']}, synthetic worst "
            f"{x['synth_worst']:.3f}",
            flush=True,
        )
    ok = [x for x in rows if x["lower_MR"] and x["synth_worst"] <= SYNTH_SLACK]
    chosen = min(ok, key=lambda x: x["ratio"]) if ok else None
    args.out.mkdir(parents=True, exist_ok=True)
    result = {
        "pack": args.pack,
        "previous": args.previous,
        "fan": fan,
        "previous_synthetic": prev,
        "candidates": rows,
        "chosen": chosen,
    }
    (args.out / "selection.json").write_text(json.dumps(result, indent=1))
    print("chosen:", (chosen["nms_radius_m"], chosen["set_nms_radius_m"]) if chosen else "none admissible")


if __name__ == "__main__":
    main()
