#!/usr/bin/env bash
# Merges the shards of scripts/datagen.sbatch into $OUT/merged and verifies the result.
# Submitted with --dependency=afterok:<array job> by scripts/submit_datagen.sh.
#SBATCH --job-name=wakesteer-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=wakesteer-merge-%j.out
set -euo pipefail
: "${WAKESTEER:?}" "${OUT:?}"
"$WAKESTEER" dataset merge -o "$OUT/merged" "$OUT"/shards/*
"$WAKESTEER" dataset verify "$OUT/merged"
