#!/usr/bin/env bash
# Both of the paper's scenarios for every agent (8 noise seeds, 0–7; n = 2000 for the search
# agents, MCTS/NN on the network baked for the model preset). MODEL=authors (the default)
# writes results/authors/scenarios/<scenario>-<agent>.json and the first run drawn beside it
# (.svg); MODEL=paper-text writes results/scenarios/… and docs/figures/scenario-<scenario>-<agent>.svg.
# Keeps existing results.
# Usage: scripts/scenarios.sh [double-lane-change|exit-special …]
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${ZERODRIVE_BIN:-target/release/zerodrive}"
[ -n "${ZERODRIVE_BIN:-}" ] || cargo build --release -q
names=("$@"); [ ${#names[@]} -gt 0 ] || names=(double-lane-change exit-special)
model="${MODEL:-authors}"
res=results; fig=docs/figures
[ "$model" = paper-text ] || { res="results/$model"; fig="$res/scenarios"; }
mkdir -p "$res/scenarios" "$fig"
for s in "${names[@]}"; do
  for a in idm idm-mobil exit-idm mcts mcts-nn; do
    out="$res/scenarios/$s-$a.json"
    if [ -s "$out" ]; then echo "keeping $out"; continue; fi
    # The committed results searched the true state (the default before the deployed `pf`).
    belief=(); case "$a" in mcts|mcts-nn) belief=(--belief true-state) ;; esac
    "$bin" scenario "$s" --agent "$a" --seed 0 --runs 8 --iterations 2000 "${belief[@]}" \
      --model "$model" --out "$fig/scenario-$s-$a.svg" --json > "$out.tmp"
    mv "$out.tmp" "$out"
    echo "wrote $out"
  done
done
