#!/usr/bin/env bash
# Redraws docs/figures/ from what the repository holds: the training logs in results/training/
# and the evaluation results in results/. The run folders of the shipped networks are not
# committed (their checkpoints are large), so the exit run's value map draws the shipped
# weights/exit.safetensors, which `zerodrive export` copied from the snapshot named in
# results/training/exit/selection.json (same f32 weights). The `authors` preset's figures
# (results/training/authors-*, whose chosen snapshots are committed, and results/authors/) go
# to <out>/authors/; its exit network is the warm-started run's (authors-exit-warm, which began
# at the 140 100-sample network of authors-exit), so its training charts are that run's.
#   scripts/figures.sh [out]   # default docs/figures
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-docs/figures}
cargo build --release --features train,figures
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/exit"
cp results/training/exit/* "$tmp/exit/"
chosen=$(sed -n 's/^ *"chosen": *\([0-9]*\).*/\1/p' results/training/exit/selection.json | head -1)
cp weights/exit.safetensors "$tmp/exit/network-$chosen.safetensors"
target/release/zerodrive figures --run results/training/continuous --run "$tmp/exit" --out "$out"
target/release/zerodrive figures --run results/training/authors-continuous \
  --run results/training/authors-exit-warm --results results/authors --out "$out/authors"
