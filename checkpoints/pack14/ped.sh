#!/usr/bin/env bash
# The pedestrian scene model of issue 22 continued: checkpoints/pack12's "mlp" arm (ab-mlp/best.pt: the vehicle's
# architecture with model.goal_target=mlp and a 50 m submap around a point 10 m ahead) trained on at lr 1e-4 (a fresh
# optimiser, x 0.3 after epoch 1) for 2 epochs on the same data. From the repository root:
# THREADS=2 bash checkpoints/pack14/ped.sh [--resume]. Data: bash checkpoints/pack10/gen.sh && bash checkpoints/pack12/gen.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
export OMP_NUM_THREADS=${THREADS:-2}
exec .venv/bin/python -m densetnt train --agent-type pedestrian --train-dir runs/pack10/data/pedestrian/train \
  --val-dir runs/pack10/data/pedestrian/val --cache-dir runs/pack10/cache -o runs/pack14/pedestrian --epochs 2 \
  --checkpoint-every 40 --batch-size 32 --set model.hidden_size=64 --set model.subgraph_depth=2 \
  --set data.train_max_goals=1024 --set micro_batch_size=16 --set data.num_workers=0 --set max_val_scenes=16 \
  --set optim.lr_step_epochs=1 --set optim.lr=1e-4 --set model.encoder=scene --set data.vectoriser.frame=polyline \
  --set model.global_radius_m=50 --set model.goal_radius_m=12 --set model.goal_context=shared \
  --set data.goals.lattice=scene --set data.goals.mode=dense --set model.map_context=map \
  --set data.vectoriser.radius_m=50 --set data.vectoriser.center_ahead_m=10 --set model.goal_target=mlp \
  --set init_weights=checkpoints/pack12/ab-mlp/best.pt "$@"
