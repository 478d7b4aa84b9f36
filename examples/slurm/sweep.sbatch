#!/usr/bin/env bash
# One shard of a sweep per task of a Slurm job array:
#
#   sbatch --array=0-3 examples/slurm/sweep.sbatch SWEEP.toml OUT [more `sweep` options]
#   covert-twin sweep merge OUT/shard-* --out OUT/merged      # after the array is done
#
# Task I of N writes OUT/shard-I with `--shard I/N`; the merged results.csv is byte for byte
# the one a single machine writes. A task that is re-run (requeued after a node failure)
# skips the points it already finished. COVERT_TWIN names the binary (default: on PATH).
#SBATCH --job-name=covert-twin-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%x-%A_%a.out
set -euo pipefail
sweep="${1:?usage: sbatch --array=0-(N-1) sweep.sbatch SWEEP.toml OUT [options]}"
out="${2:?usage: sbatch --array=0-(N-1) sweep.sbatch SWEEP.toml OUT [options]}"
shift 2
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=0-(N-1)}"
count="${SLURM_ARRAY_TASK_COUNT:?submit with sbatch --array=0-(N-1)}"
index=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
exec "${COVERT_TWIN:-covert-twin}" sweep "$sweep" --out "$out/shard-$index" \
  --shard "$index/$count" --jobs "${SLURM_CPUS_PER_TASK:-1}" "$@"
