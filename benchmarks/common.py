"""What the accuracy and learning benchmarks share: the real recorded scenes, the Argoverse focal-track row,
the synthetic test split and the Markdown table format."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np

from densetnt_rt.metrics import argoverse_metrics
from densetnt_rt.scene import Scene

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
AV2_STEPS = 60
WAYMO_STEPS = 80
SYNTH_TEST_SEED = 200000  # training uses seeds below 100000, validation 100000-199999
WAYMO_KEYS = ("minADE@3s", "minFDE@3s", "MR@3s", "minADE@5s", "minFDE@5s", "MR@5s", "minADE@8s", "minFDE@8s",
              "MR@8s", "mAP")
AV2_KEYS = ("minADE", "minFDE", "MR@2m", "brier-minFDE", "n")


def real_scenes() -> tuple[list[Scene], list[Scene]]:
    """(argoverse scenes, waymo scenes) converted with the project's readers; empty without ../shared/data."""
    if not SHARED.is_dir():
        return [], []
    from densetnt.readers import av2, waymo

    a = [s for f in av2.find_inputs([SHARED / "av2", SHARED / "av2_sensor"]) for s in av2.read_file(f)]
    w = [s for f in waymo.find_inputs([SHARED / "waymo"]) for s in waymo.read_file(f)]
    return a, w


def argoverse_row(predictor, scenes: list[Scene]) -> dict[str, float]:
    """Mean Argoverse 2 metrics over the focal tracks (targets[0]) at 6 s, K = 6; ``per_track`` lists each
    track's (scenario_id, track_id, minFDE)."""
    rows, per_track = [], []
    for scene in scenes:
        focal = replace(scene, targets=scene.targets[:1])
        (pred,) = predictor.predict(focal)
        c = scene.current_index
        gt = scene.track(focal.targets[0]).states[c + 1 : c + 1 + AV2_STEPS, :2]
        r = argoverse_metrics(pred.trajectories[:, :AV2_STEPS], pred.probabilities, gt, k=6)
        rows.append([r.min_ade, r.min_fde, r.miss, r.brier_min_fde])
        per_track.append((scene.scenario_id, focal.targets[0], round(float(r.min_fde), 3)))
    m = np.mean(rows, axis=0)
    return {"minADE": m[0], "minFDE": m[1], "MR@2m": m[2], "brier-minFDE": m[3], "n": len(rows),
            "per_track": per_track}


def synth_test_scenes(agent: str, n: int) -> Iterator[Scene]:
    """The seeded synthetic test split, generated lazily: scenes SYNTH_TEST_SEED .. + n - 1 centred on
    ``agent`` targets."""
    from densetnt.synth import generate_scene

    return (generate_scene(SYNTH_TEST_SEED + i, target_type=agent) for i in range(n))


def fmt(v) -> str:
    return f"{v:.3f}" if isinstance(v, float) else str(v)


def table(rows: dict[str, dict], keys, first: str = "predictor") -> list[str]:
    """A Markdown table: one row per name, one column per key (missing keys print nan)."""
    out = [f"| {first} | " + " | ".join(keys) + " |", "|---|" + "---|" * len(keys)]
    for name, r in rows.items():
        out.append(f"| {name} | " + " | ".join(fmt(r.get(k, float("nan"))) for k in keys) + " |")
    return out
