#!/usr/bin/env bash
# The trained MCTS/NN agent (the network baked into the core for the model preset) on the 100 fixed
# evaluation episodes (seed 1), n = 2000: int8 with the observed vehicles' true drivers
# (omniscient) and with the particle filter (pf), and f32 omniscient (the int8-vs-f32 row).
# MODEL=authors (the default: weights/authors/<case>.safetensors) writes
# results/authors/mcts-nn-<case>-<belief>-<net>-n2000.json; MODEL=paper-text
# (weights/<case>.safetensors) writes results/mcts-nn-…. Keeps existing files.
# Usage: scripts/eval-trained.sh <continuous|exit>
set -euo pipefail
cd "$(dirname "$0")/.."
case_="$1"
. scripts/eval-env.sh
mkdir -p "$res"
for run in "omniscient i8" "pf i8" "omniscient f32"; do
  set -- $run
  out="$res/mcts-nn-$case_-$1-$2-n2000.json"
  if [ -s "$out" ]; then echo "keeping $out"; continue; fi
  "$bin" eval --case "$case_" --agent mcts-nn --episodes 100 --seed 1 --iterations 2000 \
    --belief "$1" --net "$2" --model "$model" --json > "$out.tmp"
  mv "$out.tmp" "$out"
  echo "wrote $out"
done
