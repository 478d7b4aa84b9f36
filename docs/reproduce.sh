#!/usr/bin/env bash
# Reproduces the paper's figures: every sweep of scenes/sweeps/ (except ci) into OUT/NAME,
# the absorption data, and the figures with their CSVs.
#
#   bash docs/reproduce.sh [--quick] OUT [FIGURES]
#
# FIGURES defaults to OUT/figures; docs/figures holds the committed full run. --quick uses
# each sweep's [quick.axes] (CI runs it). Re-running resumes: finished points are skipped.
# Needs the release build and matplotlib (pip install matplotlib==3.11.2).
set -euo pipefail
cd "$(dirname "$0")/.."
quick=()
if [[ "${1:-}" == "--quick" ]]; then quick=(--quick); shift; fi
out="${1:?usage: docs/reproduce.sh [--quick] OUT [FIGURES]}"
figures="${2:-$out/figures}"
target="${CARGO_TARGET_DIR:-target}"
cargo build --release --locked --quiet --bin covert-twin --example atmosphere
mkdir -p "$out"
for name in section5 irs_elements carrier epsilon ue_draws regime regime_carrier; do
  start=$(date +%s)
  "$target/release/covert-twin" sweep "scenes/sweeps/$name.toml" "${quick[@]}" --out "$out/$name" 2>"$out/$name.log"
  echo "$name: $(( $(date +%s) - start )) s" | tee -a "$out/wall.txt"
done
"$target/release/examples/atmosphere" >"$out/atmosphere.csv"
python3 docs/figures.py "$out" --atmosphere "$out/atmosphere.csv" --out "$figures"
