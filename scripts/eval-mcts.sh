#!/usr/bin/env bash
# Standard MCTS at the paper's n = 2000 on the 100 fixed evaluation episodes (seed 1) of both
# cases; writes results/mcts-<case>-n2000.json. Long: about 20 min (exit) and 40 min
# (continuous) on a 2-core machine. An existing result file is kept (delete it to rerun).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
mkdir -p results
for c in exit continuous; do
  out="results/mcts-$c-n2000.json"
  if [ -s "$out" ]; then echo "keeping $out"; continue; fi
  ./target/release/zerodrive eval --case "$c" --agent mcts --episodes 100 --seed 1 \
    --iterations 2000 --belief true-state --json > "$out.tmp"
  mv "$out.tmp" "$out"
done
