#!/usr/bin/env bash
# Exact mid-epoch resume at scale: the 2-rank run of benchmarks/training.py (seed 0, the CPU recipe), SIGKILLed at
# step KILL_AT (checkpoints every EVERY steps) and resumed; its final weights against REF, the checkpoint.pt of the
# uninterrupted run (benchmarks/training.py leaves it in its work folder, ddp-seed0/).
#   bash scripts/resume_check.sh REF TRAIN_DIR VAL_DIR OUT [KILL_AT=120] [EVERY=50]
set -euo pipefail
cd "$(dirname "$0")/.."
REF=$1 TRAIN=$2 VAL=$3 OUT=$4 KILL_AT=${5:-120} EVERY=${6:-50}
PY=.venv/bin/python
rm -rf "$OUT"
RECIPE=$($PY -c "from densetnt.train.recipes import recipe_args
print(' '.join(recipe_args(['data.num_workers=1', 'log_every_steps=5', 'max_val_scenes=64'])))")
# shellcheck disable=SC2086 # RECIPE is a list of words
CMD=($PY -m torch.distributed.run --standalone --nproc_per_node=2 -m densetnt train --agent-type vehicle
  --train-dir "$TRAIN" --val-dir "$VAL" -o "$OUT" --epochs 1 --seed 0 $RECIPE --precision fp32)
export OMP_NUM_THREADS=1 PYTHONUNBUFFERED=1
DENSETNT_FAULT_KILL_AT_STEP=$KILL_AT "${CMD[@]}" --checkpoint-every "$EVERY" > "$OUT.killed.log" 2>&1 || true
"${CMD[@]}" --resume > "$OUT.resumed.log" 2>&1
$PY - "$REF" "$OUT/checkpoint.pt" <<'PY'
import sys

import torch

from densetnt.train.checkpoint import load_checkpoint

a, b = load_checkpoint(sys.argv[1]), load_checkpoint(sys.argv[2])
same = all(torch.equal(a["model"][k], b["model"][k]) for k in a["model"])
print(f"steps {a['step']} / {b['step']}, weights identical: {same}, train_loss {a['metrics']['train_loss']:.6f} / "
      f"{b['metrics']['train_loss']:.6f}, val_loss {a['metrics']['val_loss']:.6f} / {b['metrics']['val_loss']:.6f}")
sys.exit(0 if same else 1)
PY
