#!/usr/bin/env bash
# Standard MCTS (n = 2000) on the 100 fixed evaluation episodes (seed 1) of both cases, planning
# from the sensor view with the particle filter (pf) and with the true drivers (omniscient):
# the gap is the value of inferring driver intent. Writes mcts-<case>-<belief>-n2000.json;
# an existing result is kept (delete it to rerun).
# MODEL=authors (the default) writes under results/authors/, MODEL=paper-text under results/.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/eval-env.sh
mkdir -p "$res"
for c in exit continuous; do
  for b in omniscient pf; do
    out="$res/mcts-$c-$b-n2000.json"
    if [ -s "$out" ]; then echo "keeping $out"; continue; fi
    "$bin" eval --case "$c" --agent mcts --episodes 100 --seed 1 \
      --iterations 2000 --belief "$b" --model "$model" --json > "$out.tmp"
    mv "$out.tmp" "$out"
  done
done
