#!/usr/bin/env bash
# Sets up (scripts/setup.sh) and runs every test: the Rust workspace, then Python, then the
# wheel installed into a fresh venv (scripts/check_wheel.sh). CI runs this.
# `scripts/test.sh --quick`, for before a commit: the same without the Python tests marked
# `slow` (end-to-end cases of several training runs) and without the wheel check.
set -euo pipefail
cd "$(dirname "$0")/.."
quick=0
case "${1:-}" in
  --quick) quick=1 ;;
  "") ;;
  *) echo "usage: scripts/test.sh [--quick]" >&2; exit 2 ;;
esac
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/silp/target}"
scripts/setup.sh
cargo test --release --workspace --exclude silp-py
# the planner builds without the MCAP writer, the policy runtime, rapier and the QP solver
if cargo tree -p silp-graph -e normal --prefix none | grep -E '^(mcap|safetensors|rapier3d-f64|clarabel) '; then
  echo "silp-graph depends on a crate it does not use (above)" >&2
  exit 1
fi
export SILP_ENV_BIN="$CARGO_TARGET_DIR/release/silp-env"
# type-check the trainer and the python package (settings: pyproject.toml [tool.mypy])
.venv/bin/python -m mypy
if [ "$quick" = 1 ]; then
  .venv/bin/python -m pytest tests/python -q -m "not slow"
else
  .venv/bin/python -m pytest tests/python -q
fi
if [ -f python/silp/_silp.pyi ]; then
  .venv/bin/python -m mypy.stubtest silp._silp --ignore-missing-stub
fi
if [ "$quick" = 1 ]; then
  echo "quick tests passed (scripts/test.sh runs the slow ones and the wheel check too)"
  exit 0
fi
scripts/check_wheel.sh
echo "all tests passed"
