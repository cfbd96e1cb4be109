#!/usr/bin/env bash
# The pedestrian or cyclist retrain of issue 22 in the vehicle's architecture (checkpoints/pack11): the
# shared-goal-context scene model with map_context=map (densetnt/train/recipes.py SHARED_GOAL_CONTEXT), warm-started
# from the shipped pack's bundle of the same type, lr 5e-4 (x 0.3 after epoch 2), both threads; the type's own goal
# settings (free space, crosswalks) as the shipped bundle has them; a pedestrian's smaller submap (below).
# From the repository root: [THREADS=1] bash checkpoints/pack12/train.sh TYPE EPOCHS [--resume]
# Data: bash checkpoints/pack10/gen.sh (the real tune half) and bash checkpoints/pack12/gen.sh (synthetic scenes).
set -euo pipefail
cd "$(dirname "$0")/../.."
T=$1; E=$2; shift 2
export OMP_NUM_THREADS=${THREADS:-2}  # THREADS=1 beside another run
CROP=()
# a pedestrian's submap: 50 m around a point 10 m ahead, not the paper's 80 m around 30 m ahead (a walker covers
# ~15 m in 8 s; docs/decisions.md, "A pedestrian's submap")
[ "$T" = pedestrian ] && CROP=(--set data.vectoriser.radius_m=50 --set data.vectoriser.center_ahead_m=10)
exec .venv/bin/python -m densetnt train --agent-type "$T" --train-dir "runs/pack10/data/$T/train" \
  --val-dir "runs/pack10/data/$T/val" --cache-dir runs/pack10/cache -o "runs/pack12/$T" --epochs "$E" \
  --checkpoint-every 40 --batch-size 32 --set model.hidden_size=64 --set model.subgraph_depth=2 \
  --set data.train_max_goals=1024 --set micro_batch_size=16 --set data.num_workers=0 --set max_val_scenes=16 \
  --set optim.lr_step_epochs=2 --set optim.lr=5e-4 --set model.encoder=scene --set data.vectoriser.frame=polyline \
  --set model.global_radius_m=50 --set model.goal_radius_m=12 --set model.goal_context=shared \
  --set data.goals.lattice=scene --set data.goals.mode=dense --set model.map_context=map \
  --set "init_weights=runtime/densetnt_rt/models/default/$T/weights.npz" "${CROP[@]}" "$@"
