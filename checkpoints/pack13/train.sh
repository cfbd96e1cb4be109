#!/usr/bin/env bash
# The vehicle retrain of issue 22 continued with the goal-target layer (docs/decisions.md, "A goal-target hidden
# layer"): checkpoints/pack11's recipe plus model.goal_target=mlp, started from its epoch-5 weights
# (checkpoints/pack11/map/best.pt; the new layer's output starts at zero, so the run starts where pack11 stopped),
# lr 1e-4 (a fresh optimiser; x 0.3 after epoch 2), 3 epochs, both threads.
# From the repository root: bash checkpoints/pack13/train.sh [--resume]
# Data: bash checkpoints/pack10/gen.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
export OMP_NUM_THREADS=${THREADS:-2}
exec .venv/bin/python -m densetnt train --agent-type vehicle --train-dir runs/pack10/data/vehicle/train \
  --val-dir runs/pack10/data/vehicle/val --cache-dir runs/pack10/cache -o runs/pack13/vehicle --epochs 3 \
  --checkpoint-every 40 --batch-size 32 --set model.hidden_size=64 --set model.subgraph_depth=2 \
  --set data.train_max_goals=1024 --set micro_batch_size=16 --set data.num_workers=0 --set max_val_scenes=16 \
  --set optim.lr_step_epochs=2 --set optim.lr=1e-4 --set model.encoder=scene --set data.vectoriser.frame=polyline \
  --set model.global_radius_m=50 --set model.goal_radius_m=12 --set model.goal_context=shared \
  --set data.goals.lattice=scene --set data.goals.mode=dense --set model.map_context=map \
  --set model.goal_target=mlp --set init_weights=checkpoints/pack11/map/best.pt "$@"
