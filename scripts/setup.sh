#!/usr/bin/env bash
# Sets up a fresh machine: a virtual environment in .venv with the Python packages, the
# native module built in release mode (maturin develop), and the silp-env CLI.
# Idempotent; the Cargo target folder is kept outside the clone so rebuilds are quick.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/silp/target}"
PY="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q "maturin>=1.9.4,<2" "numpy>=1.24" "gymnasium>=1.1" "pytest>=8" "hypothesis>=6" "mcap>=1.2" "mypy>=1.10" "moviepy>=2.1" \
  "torch>=2.4" "stable-baselines3>=2.3" "safetensors>=0.4" "tyro>=0.8" "matplotlib>=3.7" "tensorboard>=2.14" "tqdm>=4.60" "threadpoolctl>=3.1" "ray>=2.9"
# maturin needs VIRTUAL_ENV to install into .venv
VIRTUAL_ENV="$PWD/.venv" PATH="$PWD/.venv/bin:$PATH" .venv/bin/maturin develop --release -q
cargo build --release -q -p silp-env-cli
echo "setup done: .venv ready, CLI at $CARGO_TARGET_DIR/release/silp-env"
