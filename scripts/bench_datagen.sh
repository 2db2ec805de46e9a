#!/usr/bin/env bash
# Dataset generation rates on one core, and the projected CPU-hours for the paper's
# 200,000 enhanced scenarios (the paper spent more than 5,000 CPU-hours on an HPC cluster).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/wakesteer
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
rate() { "$bin" datagen "$@" --threads 1 -o "$tmp/$RANDOM" | grep -o '[0-9.]* scenarios/s' | cut -d' ' -f1; }
standard=$(rate --kind standard --scenarios 20000 --seed 1)
enhanced=$(rate --kind enhanced --scenarios 200 --seed 1)
echo "standard: $standard scenarios/s per core"
echo "enhanced (GA 100 x 50, 100 samples each): $enhanced scenarios/s per core"
awk -v r="$enhanced" 'BEGIN { h = 200000 / r / 3600; printf "200,000 enhanced scenarios: %.1f CPU-hours (%.0fx fewer than 5,000)\n", h, 5000 / h }'
