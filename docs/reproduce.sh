#!/usr/bin/env bash
# Reproduces the paper's figures: every sweep of scenes/sweeps/ (except ci) into OUT/NAME,
# the absorption data, the data the figures need (collected into DATA) and the figures with
# their CSVs (into FIGURES).
#
#   bash docs/reproduce.sh [--quick] OUT [FIGURES [DATA]]              # on this machine
#   bash docs/reproduce.sh [--quick] --slurm N OUT [FIGURES [DATA]]    # on a Slurm cluster
#   bash docs/reproduce.sh [--quick] --shard I/N OUT                   # one of N shards
#   bash docs/reproduce.sh [--quick] --merge N OUT [FIGURES [DATA]]    # the N shards' figures
#
# FIGURES defaults to OUT/figures and DATA to OUT/data; the committed full run is
# `bash docs/reproduce.sh OUT docs/figures docs/sweeps`, which `python3 docs/figures.py` redraws
# without planning. --quick uses each sweep's [quick.axes] (CI runs it). Each sweep's points
# run in parallel on every core (`sweep --jobs`). Re-running resumes: finished points are
# skipped.
#
# On a cluster the reproduction is one command too: --slurm N submits an N-task job array
# (examples/slurm/reproduce.sbatch; `sbatch --wait`, so the command returns when it is done),
# each task running --shard I/N (every sweep's I-th share of points into OUT/NAME/shard-I),
# then --merge N merges each sweep's shards into OUT/NAME (its results.csv byte for byte the
# one a single machine writes) and draws the figures. A requeued task resumes its shard.
# COVERT_TWIN names the binary the shards run (default: this checkout's release build).
# Needs the release build and matplotlib (pip install matplotlib==3.11.2).
set -euo pipefail
cd "$(dirname "$0")/.."
usage="usage: docs/reproduce.sh [--quick] [--slurm N | --shard I/N | --merge N] OUT [FIGURES [DATA]]"
quick=()
mode=whole
while [[ "${1:-}" == --* ]]; do
  case "$1" in
  --quick) quick=(--quick); shift ;;
  --slurm | --shard | --merge) mode="${1#--}"; arg="${2:?$usage}"; shift 2 ;;
  *) echo "docs/reproduce.sh: unknown option $1; $usage" >&2; exit 2 ;;
  esac
done
out="${1:?$usage}"
figures="${2:-$out/figures}"
data="${3:-$out/data}"
target="${CARGO_TARGET_DIR:-target}"
sweeps=(section5 tolerance irs_elements carrier epsilon ue_draws regime regime_carrier surface)
count() {
  [[ "$1" =~ ^[1-9][0-9]*$ ]] || { echo "docs/reproduce.sh: N must be a positive integer, not '$1'" >&2; exit 2; }
}
if [[ -z "${COVERT_TWIN:-}" ]]; then
  cargo build --release --locked --quiet --bin covert-twin --example atmosphere
fi
bin="${COVERT_TWIN:-$target/release/covert-twin}"
mkdir -p "$out"

figures_of() {
  "$target/release/examples/atmosphere" >"$out/atmosphere.csv"
  python3 docs/figures.py --collect "$out" --atmosphere "$out/atmosphere.csv" --data "$data" --out "$figures"
}

case "$mode" in
whole)
  for name in "${sweeps[@]}"; do
    start=$(date +%s)
    "$bin" sweep "scenes/sweeps/$name.toml" "${quick[@]}" --out "$out/$name" 2>"$out/$name.log"
    echo "$name: $(( $(date +%s) - start )) s" | tee -a "$out/wall.txt"
  done
  figures_of
  ;;
shard)
  [[ "$arg" =~ ^([0-9]+)/([0-9]+)$ ]] || { echo "docs/reproduce.sh: --shard takes I/N, not '$arg'" >&2; exit 2; }
  index="${BASH_REMATCH[1]}"
  for name in "${sweeps[@]}"; do
    start=$(date +%s)
    "$bin" sweep "scenes/sweeps/$name.toml" "${quick[@]}" --shard "$arg" --out "$out/$name/shard-$index" \
      2>"$out/$name.shard-$index.log"
    echo "$name shard $arg: $(( $(date +%s) - start )) s" | tee -a "$out/wall-shard-$index.txt"
  done
  ;;
merge)
  count "$arg"
  for name in "${sweeps[@]}"; do
    shards=()
    for ((i = 0; i < arg; i++)); do shards+=("$out/$name/shard-$i"); done
    rm -rf "$out/$name/merged"
    "$bin" sweep merge "${shards[@]}" --out "$out/$name/merged" >/dev/null
    # The merged sweep where a whole run puts it (OUT/NAME), beside its shards.
    for f in "$out/$name/merged"/*; do rm -rf "$out/$name/$(basename "$f")"; mv "$f" "$out/$name/"; done
    rmdir "$out/$name/merged"
  done
  figures_of
  ;;
slurm)
  count "$arg"
  sbatch --wait --quiet --array="0-$((arg - 1))" --chdir="$PWD" --output="$out/slurm-%a.out" \
    --export=ALL,COVERT_TWIN="$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")" \
    examples/slurm/reproduce.sbatch "${quick[@]}" "$out"
  bash docs/reproduce.sh "${quick[@]}" --merge "$arg" "$out" "$figures" "$data"
  ;;
esac
