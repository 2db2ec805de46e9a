#!/usr/bin/env bash
# One dataset shard per job-array task. Submit with scripts/submit_datagen.sh, or by hand:
#   WAKESTEER=/path/to/wakesteer OUT=/shared/data DATAGEN_ARGS="--kind enhanced --scenarios 200000 --seed 1" \
#   sbatch --array=0-63 scripts/datagen.sbatch
# Task I of N writes the part files I, I+N, ... to $OUT/shards/I.
#SBATCH --job-name=wakesteer-datagen
#SBATCH --cpus-per-task=1
#SBATCH --output=wakesteer-datagen-%A_%a.out
set -euo pipefail
: "${WAKESTEER:?path to the wakesteer binary}" "${OUT:?dataset root}" "${DATAGEN_ARGS:?datagen arguments}"
count="${SLURM_ARRAY_TASK_COUNT:?submit as a job array}"
id="${SLURM_ARRAY_TASK_ID:?}"
# shellcheck disable=SC2086 # DATAGEN_ARGS is a list of words
"$WAKESTEER" datagen $DATAGEN_ARGS --shard "$id/$count" --threads "${SLURM_CPUS_PER_TASK:-1}" \
    -o "$OUT/shards/$id"
