#!/usr/bin/env bash
# Pedestrian and cyclist training data for the retrain of issue 22 in the vehicle's architecture, from the
# repository root: 1500 synthetic scenes per type (seeds from 0; every scene holds a target of that type), 80
# validation scenes (seeds from 100000) and the real waymo_gd tune half x4 (from checkpoints/pack10/gen.sh, which
# writes it for every type). The recipe of the shipped pack's pedestrian and cyclist (scripts/train_pack.py).
# Deterministic: the same files every time. WORKERS (default 2) synth processes.
set -euo pipefail
cd "$(dirname "$0")/../.."
W=${WORKERS:-2}
for T in pedestrian cyclist; do
  D=runs/pack10/data/$T
  .venv/bin/python -m densetnt synth --target-type $T --workers "$W" -n 1500 --seed 0 -o $D/train
  .venv/bin/python -m densetnt synth --target-type $T --workers "$W" -n 80 --seed 100000 -o $D/val
done
