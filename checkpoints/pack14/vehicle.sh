#!/usr/bin/env bash
# The vehicle scene model with a wider global graph (docs/decisions.md, "The scene model's far misses"): pack13's
# model (checkpoints/pack13: scene encoder, shared goal context, map_context map, goal_target mlp) with
# model.global_radius_m 100 instead of 50 (the same weights: the radius is a mask, not a parameter), fine-tuned from
# pack13's last best.pt (INIT, default checkpoints/pack13/vehicle/best.pt) at lr 1e-4 (a fresh optimiser) for
# EPOCHS (default 1) epochs. From the repository root: bash checkpoints/pack14/vehicle.sh [--resume].
# Data: bash checkpoints/pack10/gen.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
export OMP_NUM_THREADS=${THREADS:-2}
exec .venv/bin/python -m densetnt train --agent-type vehicle --train-dir runs/pack10/data/vehicle/train \
  --val-dir runs/pack10/data/vehicle/val --cache-dir runs/pack10/cache -o runs/pack14/vehicle --epochs "${EPOCHS:-1}" \
  --checkpoint-every 40 --batch-size 32 --set model.hidden_size=64 --set model.subgraph_depth=2 \
  --set data.train_max_goals=1024 --set micro_batch_size=16 --set data.num_workers=0 --set max_val_scenes=16 \
  --set optim.lr_step_epochs=2 --set optim.lr=1e-4 --set model.encoder=scene --set data.vectoriser.frame=polyline \
  --set model.global_radius_m=100 --set model.goal_radius_m=12 --set model.goal_context=shared \
  --set data.goals.lattice=scene --set data.goals.mode=dense --set model.map_context=map \
  --set model.goal_target=mlp --set "init_weights=${INIT:-checkpoints/pack13/vehicle/best.pt}" "$@"
