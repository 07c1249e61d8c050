#!/usr/bin/env bash
# Builds the wheel and installs it into a fresh virtual environment (no repository on the
# path): the native module, the gymnasium envs and the trainer's entry points must all come
# from the wheel, on the oldest gymnasium the package declares (1.1.0). torch is left out (the
# `train` extra); tyro, which the CLIs parse with, is installed beside it.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/silp/target}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
.venv/bin/maturin build --release -q -o "$tmp/dist" >/dev/null
python3 -m venv "$tmp/venv"
"$tmp/venv/bin/python" -m pip install -q "$tmp"/dist/silp-*.whl "gymnasium==1.1.0" "tyro>=0.8"
cd "$tmp"
"$tmp/venv/bin/python" - <<'PY'
import gymnasium as gym
from gymnasium.utils.env_checker import check_env
import silp, trainer.config
assert gym.__version__ == "1.1.0", gym.__version__
env = gym.make("silp/Reach-Task2-v0", render_mode="rgb_array")
check_env(env.unwrapped)
obs, _ = env.reset(seed=0)
assert env.render().shape == (240, 320, 3)
venv = gym.make_vec("silp/Reach-Task2-v0", num_envs=3, vectorization_mode="vector_entry_point")
venv.reset(seed=0)
for _ in range(120):
    venv.step(venv.action_space.sample())
assert silp.__file__.startswith(__import__("sys").prefix), silp.__file__
assert trainer.config.__file__.startswith(__import__("sys").prefix), trainer.config.__file__
assert trainer.config.TrainConfig().env.success_radius == silp.DEFAULT_SUCCESS_RADIUS
PY
"$tmp/venv/bin/silp-train" --help >/dev/null
"$tmp/venv/bin/silp-eval" --help >/dev/null
echo "wheel check passed: silp (on gymnasium 1.1.0), trainer and the silp-train / silp-eval entry points run from a fresh venv"
