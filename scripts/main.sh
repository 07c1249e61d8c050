#!/usr/bin/env bash
# The main job. For now (the trainer is a later issue): set up, roll out a random policy
# on Task 2, and write an MCAP file you can open in Foxglove.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/silp/target}"
scripts/setup.sh
mkdir -p runs
"$CARGO_TARGET_DIR/release/silp-env" rollout --task 2 --episodes 20 --seed 0 --policy random --out runs/task2_random.mcap
echo "open runs/task2_random.mcap in Foxglove (File > Open local file)"
