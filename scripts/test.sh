#!/usr/bin/env bash
# Runs every test: cargo's suites, then the Python checks against independent oracles
# (PyWake run live). Needs only the Rust toolchain, Python 3 and pip.
set -euo pipefail
cd "$(dirname "$0")/.."
python="$(scripts/python_env.sh test)"
cargo build --bins
cargo test
WAKESTEER_BIN="$PWD/target/debug/wakesteer" "$python" -m pytest -q tests/python
bash tests/slurm/run.sh
