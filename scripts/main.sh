#!/usr/bin/env bash
# The main job: set up, train SAC-SILP on Task 2 with the default budget, evaluate on the
# fixed evaluation set, and leave the learning curve, the policy and an MCAP of its
# rollouts in runs/main/task2_sac_silp_s0/. Resumable: run it again to continue a
# run that was cut off. Budget: EPOCHS (default 300 of the paper's 1000; each epoch is 10
# episodes and 64 updates), e.g. `EPOCHS=1000 ./scripts/main.sh` for the paper's protocol.
# The exported policy is a running average of the actor's weights (--actor-ema 0.0002
# --export-ema, ours; training is unchanged by it): with these settings at epoch 300, on the
# first reading of Task 2, it evaluated at 87 and 87 % against the actor's 81 and 75 % (seeds
# 0 and 1, REPRODUCTION.md); curves.png has both. At the end the actor and the average
# also run once on 1000 test episodes of their own (--test-episodes, the test/ and
# test_ema0.0002/ columns of the last metrics row; ~1 min).
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/silp/target}"
EPOCHS="${EPOCHS:-300}"
scripts/setup.sh
run=runs/main/task2_sac_silp_s0
.venv/bin/silp-train --task 2 --algo sac --method silp --seed 0 --epochs "$EPOCHS" \
  --out runs/main --resume --mcap-episodes 10 --actor-ema 0.0002 --export-ema --test-episodes 1000
.venv/bin/silp-eval --policy "$run/actor.safetensors" --task 2 --episodes 100
echo "learning curve: $run/curves.png"
echo "policy:         $run/actor.safetensors"
echo "rollouts:       $run/policy.mcap (open in Foxglove)"
echo "metrics:        $run/metrics.csv (TensorBoard: $run/tb)"
