#!/usr/bin/env bash
# One shard of the whole reproduction per task of a Slurm job array: task I of N runs every
# sweep's I-th share of points (docs/reproduce.sh --shard I/N). `docs/reproduce.sh --slurm N`
# submits it and merges the shards into the figures when the array is done:
#
#   bash docs/reproduce.sh [--quick] --slurm 4 OUT
#
# or by hand: sbatch --array=0-3 examples/slurm/reproduce.sbatch [--quick] OUT, then
# bash docs/reproduce.sh [--quick] --merge 4 OUT. COVERT_TWIN names the binary.
#SBATCH --job-name=covert-twin-reproduce
#SBATCH --output=slurm-%x-%A_%a.out
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=0-(N-1)}"
count="${SLURM_ARRAY_TASK_COUNT:?submit with sbatch --array=0-(N-1)}"
index=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
quick=()
if [[ "${1:-}" == "--quick" ]]; then quick=(--quick); shift; fi
out="${1:?usage: sbatch --array=0-(N-1) reproduce.sbatch [--quick] OUT}"
exec bash docs/reproduce.sh "${quick[@]}" --shard "$index/$count" "$out"
