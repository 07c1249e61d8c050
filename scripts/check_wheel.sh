#!/usr/bin/env bash
# Builds the wheel and installs it into a fresh virtual environment (no repository on the
# path): the native module, the gymnasium envs and the trainer's entry points must all come
# from the wheel. torch is left out (the `train` extra); tyro, which the CLIs parse with, is
# installed beside it.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/silp/target}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
.venv/bin/maturin build --release -q -o "$tmp/dist" >/dev/null
python3 -m venv "$tmp/venv"
"$tmp/venv/bin/python" -m pip install -q "$tmp"/dist/silp-*.whl "tyro>=0.8"
cd "$tmp"
"$tmp/venv/bin/python" - <<'PY'
import gymnasium as gym
import silp, trainer.config
env = gym.make("silp/Reach-Task2-v0")
obs, _ = env.reset(seed=0)
assert silp.__file__.startswith(__import__("sys").prefix), silp.__file__
assert trainer.config.__file__.startswith(__import__("sys").prefix), trainer.config.__file__
assert trainer.config.TrainConfig().success_radius == silp.DEFAULT_SUCCESS_RADIUS
PY
"$tmp/venv/bin/silp-train" --help >/dev/null
"$tmp/venv/bin/silp-eval" --help >/dev/null
echo "wheel check passed: silp, trainer and the silp-train / silp-eval entry points run from a fresh venv"
