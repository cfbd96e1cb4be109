#!/usr/bin/env bash
# The A/B's training data, from the repository root: 3000 synthetic vehicle scenes (seeds from 0), 80 validation
# scenes (seeds from 100000) and the real tune half of ../shared/data/waymo_gd four times (densetnt.realdata; the
# report half, the Waymo fixtures and Argoverse 2 are never trained on). Deterministic: the same files every time.
set -euo pipefail
cd "$(dirname "$0")/../.."
D=runs/pack10/data/vehicle
.venv/bin/python -m densetnt synth --target-type vehicle --workers 2 -n 3000 --seed 0 -o $D/train
.venv/bin/python -m densetnt synth --target-type vehicle --workers 2 -n 80 --seed 100000 -o $D/val
.venv/bin/python - <<'PY'
import sys
from pathlib import Path

sys.path.insert(0, "scripts")
from train_pack import write_real_tune

write_real_tune(Path("runs/pack10/data"), 4)
PY
