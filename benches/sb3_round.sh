#!/usr/bin/env bash
# One side-by-side round of update throughput: SB3, ours (bench_updates.py), SB3 again,
# all pinned to one core. ANCHORS: a copy of shared/anchors (bench_sb3.py needs torch and
# stable-baselines3; this project's .venv has both). SB3: the anchor's algorithm and
# network (default "sac 256,256"; "ddpg 400,300" for DDPG). Prints JSON lines.
# Usage: ANCHORS=~/anchors CORE=1 [SB3="ddpg 400,300"] benches/sb3_round.sh [bench_updates.py options]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
anchors="${ANCHORS:?set ANCHORS to a copy of shared/anchors}"
core="${CORE:-1}"
py="$root/.venv/bin/python"
args=("$@")
[ ${#args[@]} -gt 0 ] || args=(--only sac-256,sac-paper --precisions fp32,bf16 --n 400 --reps 3)
read -r sb3_algo sb3_arch <<< "${SB3:-sac 256,256}"
sb3() { (cd "$anchors" && taskset -c "$core" "$py" bench_sb3.py "$sb3_algo" 1 --arch "$sb3_arch" --warm 1200 --window 2000 2>/dev/null | tail -1); }
sb3
taskset -c "$core" "$py" "$root/benches/bench_updates.py" "${args[@]}"
sb3
