#!/usr/bin/env bash
# The goal-target A/B on pedestrians (docs/decisions.md, "A goal-target hidden layer"): both arms start from the
# pedestrian retrain's epoch 3 (runs/pack12/pedestrian/best.pt) and train 2 more epochs at lr 3e-4 on the same
# data in the same order; arm "mlp" adds model.goal_target=mlp (its output weights start at zero, so it starts
# where arm "add" does). From the repository root: THREADS=1 bash checkpoints/pack12/ab.sh add|mlp [--resume]
set -euo pipefail
cd "$(dirname "$0")/../.."
ARM=$1; shift
export OMP_NUM_THREADS=${THREADS:-2}
exec .venv/bin/python -m densetnt train --agent-type pedestrian --train-dir runs/pack10/data/pedestrian/train \
  --val-dir runs/pack10/data/pedestrian/val --cache-dir runs/pack10/cache -o "runs/pack12/ab-$ARM" --epochs 2 \
  --checkpoint-every 40 --batch-size 32 --set model.hidden_size=64 --set model.subgraph_depth=2 \
  --set data.train_max_goals=1024 --set micro_batch_size=16 --set data.num_workers=0 --set max_val_scenes=16 \
  --set optim.lr_step_epochs=2 --set optim.lr=3e-4 --set model.encoder=scene --set data.vectoriser.frame=polyline \
  --set model.global_radius_m=50 --set model.goal_radius_m=12 --set model.goal_context=shared \
  --set data.goals.lattice=scene --set data.goals.mode=dense --set model.map_context=map \
  --set data.vectoriser.radius_m=50 --set data.vectoriser.center_ahead_m=10 --set model.goal_target=$ARM \
  --set init_weights=runs/pack12/pedestrian/best.pt "$@"
