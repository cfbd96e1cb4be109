#!/usr/bin/env bash
# checkpoints/pack15's vehicle scene model with the lane graph in its route head (`model.goal_route: lane`,
# `data.vectoriser.lane_route: true`; docs/decisions.md "The target's lane graph"): every map element's relation to
# the target's lane (reachable along successors, route distance, lane changes; runtime/densetnt_rt/vectorise/
# lane_route.py) enters the route head through zero-started weights, fine-tuned from pack15's epoch 1 (INIT) at lr
# 1e-4 for EPOCHS (default 1) epochs, the route head at 30x that rate. From the repository root:
# bash checkpoints/pack16/vehicle.sh [--resume]. Data: bash checkpoints/pack10/gen.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
export OMP_NUM_THREADS=${THREADS:-2}
exec .venv/bin/python -m densetnt train --agent-type vehicle --train-dir runs/pack10/data/vehicle/train \
  --val-dir runs/pack10/data/vehicle/val --cache-dir runs/pack10/cache -o "${OUT:-runs/pack16/vehicle}" \
  --epochs "${EPOCHS:-1}" --checkpoint-every 40 --batch-size 32 --set model.hidden_size=64 \
  --set model.subgraph_depth=2 --set data.train_max_goals=1024 --set micro_batch_size=16 --set data.num_workers=0 \
  --set max_val_scenes=16 --set optim.lr_step_epochs=2 --set optim.lr=1e-4 --set model.encoder=scene \
  --set data.vectoriser.frame=polyline --set model.global_radius_m=50 --set model.goal_radius_m=12 \
  --set model.goal_context=shared --set data.goals.lattice=scene --set data.goals.mode=dense \
  --set model.map_context=map --set model.goal_target=mlp --set model.goal_route=lane \
  --set data.vectoriser.lane_route=true --set optim.route_lr_factor=30 \
  --set "init_weights=${INIT:-checkpoints/pack15/vehicle/best.pt}" "$@"
