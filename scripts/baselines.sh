#!/usr/bin/env bash
# Evaluates the three rule-based baselines on both cases (100 episodes, seed 1) and prints one
# JSON line each: the source of the baseline table in README.md.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
for c in continuous exit; do
  for a in idm idm-mobil exit-idm; do
    ./target/release/zerodrive eval --case "$c" --agent "$a" --episodes 100 --seed 1 --json
  done
done
