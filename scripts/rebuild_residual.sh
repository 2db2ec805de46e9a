#!/usr/bin/env bash
# Rebuilds the shipped residual surrogate (models/wakesteer-residual) from nothing: its
# dataset (wakesteer's own niayifar/gq4x4 data, deep-wakes sampling) and its 500 training
# steps, about 3 minutes on the 2-core development machine. On this data the prior is the
# data's own model, so the loss is zero throughout and the correction stays zero.
#   scripts/rebuild_residual.sh [WORK_DIR]   (default: rebuild/residual)
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-rebuild/residual}
bin=target/release/wakesteer
cargo build --release --quiet
mkdir -p "$work"
[ -f "$work/data/manifest.json" ] || "$bin" datagen --kind standard --scenarios 20000 --seed 11 \
    --sampling deep-wakes -o "$work/data"
"$bin" train --data "$work/data" --preset residual --steps 500 --batch 64 --lr 1e-3 \
    --warmup 50 --validate-every 250 -o "$work/model"
"$bin" evaluate --model "$work/model" --data "$work/data" --plots "$work/model/evaluation"
