#!/usr/bin/env bash
# Evaluates the three rule-based baselines on both cases (100 episodes, seed 1); writes
# results/baselines/<case>-<agent>.json (the reference lines of the figures and RESULTS.md's
# baseline rows) and prints each as one JSON line.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
mkdir -p results/baselines
for c in continuous exit; do
  for a in idm idm-mobil exit-idm; do
    ./target/release/zerodrive eval --case "$c" --agent "$a" --episodes 100 --seed 1 --json \
      | tee "results/baselines/$c-$a.json"
  done
done
