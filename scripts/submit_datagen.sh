#!/usr/bin/env bash
# Submits a dataset as a Slurm job array of SHARDS tasks plus a dependent merge-and-verify job.
# Usage: scripts/submit_datagen.sh SHARDS OUT DATAGEN_ARGS...
# Prints the two job ids (array, merge).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
shards="$1" out="$2"
shift 2
export WAKESTEER="${WAKESTEER:-$here/../target/release/wakesteer}" OUT="$out" DATAGEN_ARGS="$*"
mkdir -p "$OUT/shards"
array=$(sbatch --parsable --chdir="$OUT" --array="0-$((shards - 1))" "$here/datagen.sbatch")
merge=$(sbatch --parsable --chdir="$OUT" --dependency="afterok:$array" "$here/dataset_merge.sbatch")
echo "$array $merge"
