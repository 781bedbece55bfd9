#!/usr/bin/env bash
# Evaluates the three rule-based baselines on both cases (100 episodes, seed 1); writes
# <case>-<agent>.json (the reference lines of the figures and RESULTS.md's baseline rows) and
# prints each as one JSON line. MODEL=authors (the default) writes results/authors/baselines/,
# MODEL=paper-text results/baselines/.
set -euo pipefail
cd "$(dirname "$0")/.."
model="${MODEL:-authors}"
dir=results/baselines; [ "$model" = paper-text ] || dir="results/$model/baselines"
cargo build --release -q
mkdir -p "$dir"
for c in continuous exit; do
  for a in idm idm-mobil exit-idm; do
    ./target/release/zerodrive eval --case "$c" --agent "$a" --episodes 100 --seed 1 --model "$model" --json \
      | tee "$dir/$c-$a.json"
  done
done
