#!/usr/bin/env bash
# Standard MCTS at the paper's n = 2000 on the 100 fixed evaluation episodes (seed 1) of both
# cases; writes mcts-<case>-n2000.json. Long: about 5 min (exit) and 22 min
# (continuous) on a 2-core machine (`paper-text`, session 24). An existing result file is kept (delete it to rerun).
# MODEL=authors (the default) writes under results/authors/, MODEL=paper-text under results/.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/eval-env.sh
mkdir -p "$res"
for c in exit continuous; do
  out="$res/mcts-$c-n2000.json"
  if [ -s "$out" ]; then echo "keeping $out"; continue; fi
  "$bin" eval --case "$c" --agent mcts --episodes 100 --seed 1 \
    --iterations 2000 --belief true-state --model "$model" --json > "$out.tmp"
  mv "$out.tmp" "$out"
done
