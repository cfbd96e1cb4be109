"""Store what the installed default pack predicts on the runtime's example scenes, for the test that checks the
committed pack still gives exactly that (tests/runtime/test_default_pack.py). Run after installing a new pack
(scripts/train_pack.py does).

    python scripts/pack_snapshot.py [--out tests/runtime/data/default_pack_examples.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import densetnt_rt
from densetnt_rt.model.pack import default_pack, find_manifests
from densetnt_rt.predictor import Predictor
from densetnt_rt.scene.io import load_scene

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = Path(densetnt_rt.__file__).parent / "examples"
OUT = ROOT / "tests" / "runtime" / "data" / "default_pack_examples.json"


def snapshot() -> dict:
    """Per example scene and target: the K probabilities and the K 3 / 5 / 8 s goals (rounded to 1e-6 / 1 mm),
    with the model ids of the pack."""
    predictor = Predictor.load()
    out = {"models": {m.agent_type: m.raw["model_id"] for m in find_manifests(default_pack())}, "scenes": {}}
    for path in sorted(EXAMPLES.glob("*.json.gz")):
        preds = predictor.predict(load_scene(path), path.name)
        out["scenes"][path.name] = {
            p.track_id: {
                "model": p.model,
                "probabilities": [round(float(x), 6) for x in p.probabilities],
                "goals": p.goals.round(3).tolist(),
            }
            for p in preds
        }
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(snapshot(), indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
