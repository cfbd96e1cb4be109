#!/usr/bin/env bash
# The vehicle scene model with the element route head (checkpoints/pack15's recipe, `model.goal_route: element`),
# trained on from pack15's epoch 1 for four epochs: lr 1e-4 for two, then 3e-5 for two (the recipe's
# optim.lr_step_epochs=2, lr_gamma 0.3). From the repository root: bash checkpoints/pack17/vehicle.sh [--resume]. Data: bash
# checkpoints/pack10/gen.sh. Why: docs/decisions.md, "More epochs of the scene line".
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-runs/pack17/vehicle} EPOCHS=${EPOCHS:-4} INIT=checkpoints/pack15/vehicle/best.pt \
  exec bash checkpoints/pack15/vehicle.sh "$@"
