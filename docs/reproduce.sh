#!/usr/bin/env bash
# Reproduces the paper's figures: every sweep of scenes/sweeps/ (except ci) into OUT/NAME,
# the absorption data, the data the figures need (collected into DATA) and the figures with
# their CSVs (into FIGURES).
#
#   bash docs/reproduce.sh [--quick] OUT [FIGURES [DATA]]
#
# FIGURES defaults to OUT/figures and DATA to OUT/data; the committed full run is
# `bash docs/reproduce.sh OUT docs/figures docs/sweeps`, which `python3 docs/figures.py` redraws
# without planning. --quick uses each sweep's [quick.axes] (CI runs it). Re-running resumes:
# finished points are skipped.
# Needs the release build and matplotlib (pip install matplotlib==3.11.2).
set -euo pipefail
cd "$(dirname "$0")/.."
quick=()
if [[ "${1:-}" == "--quick" ]]; then quick=(--quick); shift; fi
out="${1:?usage: docs/reproduce.sh [--quick] OUT [FIGURES [DATA]]}"
figures="${2:-$out/figures}"
data="${3:-$out/data}"
target="${CARGO_TARGET_DIR:-target}"
cargo build --release --locked --quiet --bin covert-twin --example atmosphere
mkdir -p "$out"
for name in section5 tolerance irs_elements carrier epsilon ue_draws regime regime_carrier; do
  start=$(date +%s)
  "$target/release/covert-twin" sweep "scenes/sweeps/$name.toml" "${quick[@]}" --out "$out/$name" 2>"$out/$name.log"
  echo "$name: $(( $(date +%s) - start )) s" | tee -a "$out/wall.txt"
done
"$target/release/examples/atmosphere" >"$out/atmosphere.csv"
python3 docs/figures.py --collect "$out" --atmosphere "$out/atmosphere.csv" --data "$data" --out "$figures"
