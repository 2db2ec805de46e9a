#!/usr/bin/env bash
# Every benchmark in one run: criterion for wakesteer, then the comparison against PyWake
# and FLORIS on the same cases. Figures for the README come from here.
set -euo pipefail
cd "$(dirname "$0")/.."
python="$(scripts/python_env.sh bench)"
cargo build --release --bins
cargo bench --bench wake -- --warm-up-time 1 --measurement-time 5
"$python" scripts/bench_wake.py
"$python" scripts/bench_optimise.py
bash scripts/bench_datagen.sh
"$python" scripts/bench_control.py || true  # reports its figures even when above target
