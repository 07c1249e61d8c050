#!/usr/bin/env bash
# Sets up (scripts/setup.sh) and runs every test: the Rust workspace, then Python, then the
# wheel installed into a fresh venv (scripts/check_wheel.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/silp/target}"
scripts/setup.sh
cargo test --release --workspace --exclude silp-py
# the planner builds without the MCAP writer, the policy runtime, rapier and the QP solver
if cargo tree -p silp-graph -e normal --prefix none | grep -E '^(mcap|safetensors|rapier3d-f64|clarabel) '; then
  echo "silp-graph depends on a crate it does not use (above)" >&2
  exit 1
fi
export SILP_ENV_BIN="$CARGO_TARGET_DIR/release/silp-env"
.venv/bin/python -m pytest tests/python -q
if [ -f python/silp/_silp.pyi ]; then
  .venv/bin/python -m mypy.stubtest silp._silp --ignore-missing-stub
fi
scripts/check_wheel.sh
echo "all tests passed"
