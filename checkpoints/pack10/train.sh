#!/usr/bin/env bash
# One arm of the map_context A/B (docs/decisions.md, "Map polylines that see the map alone"), one thread, from the
# repository root: bash checkpoints/pack10/train.sh map|joint [--resume]
# To resume in a new checkout: bash checkpoints/pack10/gen.sh (the same synthetic scenes, seeds 0 and 100000, and
# the real tune half, deterministic), then mkdir -p runs/pack10/ARM && cp checkpoints/pack10/ARM/* runs/pack10/ARM/
# and run this with --resume (it continues mid-epoch exactly where the checkpoint stopped).
set -euo pipefail
cd "$(dirname "$0")/../.."
ARM=$1
shift
export OMP_NUM_THREADS=1
exec .venv/bin/python -m densetnt train --agent-type vehicle --train-dir runs/pack10/data/vehicle/train \
  --val-dir runs/pack10/data/vehicle/val --cache-dir runs/pack10/cache -o "runs/pack10/$ARM" --epochs 6 \
  --checkpoint-every 40 --batch-size 32 --set model.hidden_size=64 --set model.subgraph_depth=2 \
  --set data.train_max_goals=1024 --set micro_batch_size=16 --set data.num_workers=0 --set max_val_scenes=16 \
  --set optim.lr_step_epochs=3 --set model.encoder=scene --set data.vectoriser.frame=polyline \
  --set model.global_radius_m=50 --set model.goal_radius_m=12 --set model.goal_context=shared \
  --set data.goals.lattice=scene --set data.goals.mode=dense --set "model.map_context=$ARM" "$@"
