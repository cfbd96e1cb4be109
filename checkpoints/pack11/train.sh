#!/usr/bin/env bash
# The vehicle retrain of issue 22 (docs/decisions.md, "The retrain: map context, warm-started from the pack"):
# the shared-goal-context scene model with map_context=map, warm-started from the shipped pack's vehicle weights,
# both cores. From the repository root: bash checkpoints/pack11/train.sh [--resume]
# Data: bash checkpoints/pack10/gen.sh (the same synthetic scenes and real tune half as the map_context A/B).
# To resume in a new checkout: mkdir -p runs/pack11/map && cp checkpoints/pack11/map/* runs/pack11/map/, then
# this script with --resume.
set -euo pipefail
cd "$(dirname "$0")/../.."
export OMP_NUM_THREADS=2
exec .venv/bin/python -m densetnt train --agent-type vehicle --train-dir runs/pack10/data/vehicle/train \
  --val-dir runs/pack10/data/vehicle/val --cache-dir runs/pack10/cache -o runs/pack11/map --epochs 6 \
  --checkpoint-every 40 --batch-size 32 --set model.hidden_size=64 --set model.subgraph_depth=2 \
  --set data.train_max_goals=1024 --set micro_batch_size=16 --set data.num_workers=0 --set max_val_scenes=16 \
  --set optim.lr_step_epochs=3 --set optim.lr=5e-4 --set model.encoder=scene --set data.vectoriser.frame=polyline \
  --set model.global_radius_m=50 --set model.goal_radius_m=12 --set model.goal_context=shared \
  --set data.goals.lattice=scene --set data.goals.mode=dense --set model.map_context=map \
  --set init_weights=runtime/densetnt_rt/models/default/vehicle/weights.npz "$@"
