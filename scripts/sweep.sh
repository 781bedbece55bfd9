#!/usr/bin/env bash
# Performance against the number of search iterations n (the paper's figures): MCTS/NN (the
# int8 network baked for the model preset) and standard MCTS, both searching the observed vehicles with their true
# drivers (--belief omniscient, as the authors' runs), on the 100 evaluation episodes (seed 1).
# MODEL=authors (the default) writes results/authors/sweep/<case>-<agent>-n<n>.json,
# MODEL=paper-text results/sweep/…; an existing file is kept (delete it to rerun).
# Usage: scripts/sweep.sh <continuous|exit> <mcts-nn|mcts> [n …]
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/eval-env.sh
case_="$1"; agent="$2"; shift 2
ns=("$@"); [ ${#ns[@]} -gt 0 ] || ns=(1 3 10 30 100 300 1000 2000)
mkdir -p "$res/sweep"
for n in "${ns[@]}"; do
  out="$res/sweep/$case_-$agent-n$n.json"
  if [ -s "$out" ]; then echo "keeping $out"; continue; fi
  "$bin" eval --case "$case_" --agent "$agent" --episodes 100 --seed 1 --iterations "$n" \
    --belief omniscient --model "$model" --json > "$out.tmp"
  mv "$out.tmp" "$out"
  echo "wrote $out"
done
