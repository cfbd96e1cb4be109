#!/usr/bin/env bash
# The vehicle scene model with the target's element distribution (`model.goal_route: element`, docs/decisions.md
# "The scene model's far misses"): checkpoints/pack13's model (scene encoder, 50 m global graph, shared goal context,
# map_context map, goal_target mlp) plus the route head, fine-tuned from pack13's epoch 3 (INIT) at lr 1e-4 for
# EPOCHS (default 1) epochs: the same start, rate and length as checkpoints/pack14's first epoch, whose one change
# was a 100 m global graph. The route head reads the encoder's features detached and, being new, learns at 30x the
# rate (optim.route_lr_factor). From the repository root: bash checkpoints/pack15/vehicle.sh [--resume].
# Data: bash checkpoints/pack10/gen.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
export OMP_NUM_THREADS=${THREADS:-2}
exec .venv/bin/python -m densetnt train --agent-type vehicle --train-dir runs/pack10/data/vehicle/train \
  --val-dir runs/pack10/data/vehicle/val --cache-dir runs/pack10/cache -o "${OUT:-runs/pack15/vehicle}" \
  --epochs "${EPOCHS:-1}" --checkpoint-every 40 --batch-size 32 --set model.hidden_size=64 \
  --set model.subgraph_depth=2 --set data.train_max_goals=1024 --set micro_batch_size=16 --set data.num_workers=0 \
  --set max_val_scenes=16 --set optim.lr_step_epochs=2 --set optim.lr=1e-4 --set model.encoder=scene \
  --set data.vectoriser.frame=polyline --set model.global_radius_m=50 --set model.goal_radius_m=12 \
  --set model.goal_context=shared --set data.goals.lattice=scene --set data.goals.mode=dense \
  --set model.map_context=map --set model.goal_target=mlp --set model.goal_route=element --set optim.route_lr_factor=30 \
  --set "init_weights=${INIT:-checkpoints/pack13/vehicle/best.pt}" "$@"
