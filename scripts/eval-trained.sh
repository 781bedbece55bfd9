#!/usr/bin/env bash
# The trained MCTS/NN agent (the weights baked from weights/<case>.safetensors) on the 100 fixed
# evaluation episodes (seed 1), n = 2000: int8 with the observed vehicles' true drivers
# (omniscient) and with the particle filter (pf), and f32 omniscient (the int8-vs-f32 row).
# Writes results/mcts-nn-<case>-<belief>-<net>-n2000.json; keeps existing files.
# MODEL=authors evaluates the authors' model preset with weights/authors/<case>.safetensors
# instead and writes under results/authors/.
# Usage: scripts/eval-trained.sh <continuous|exit>
set -euo pipefail
cd "$(dirname "$0")/.."
case_="$1"
model="${MODEL:-paper-text}"
res=results; [ "$model" = paper-text ] || res="results/$model"
net=(); [ "$model" = paper-text ] || net=(--weights "weights/$model/$case_.safetensors")
bin="${ZERODRIVE_BIN:-target/release/zerodrive}"
[ -n "${ZERODRIVE_BIN:-}" ] || cargo build --release -q
mkdir -p "$res"
for run in "omniscient i8" "pf i8" "omniscient f32"; do
  set -- $run
  out="$res/mcts-nn-$case_-$1-$2-n2000.json"
  if [ -s "$out" ]; then echo "keeping $out"; continue; fi
  "$bin" eval --case "$case_" --agent mcts-nn --episodes 100 --seed 1 --iterations 2000 \
    --belief "$1" --net "$2" --model "$model" "${net[@]}" --json > "$out.tmp"
  mv "$out.tmp" "$out"
  echo "wrote $out"
done
