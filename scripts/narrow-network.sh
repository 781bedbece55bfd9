#!/usr/bin/env bash
# The narrow-network experiment (M8; BENCHMARKS.md "A narrower network"): what a network with
# narrower layers than the authors' 32/64/32 costs on the Cortex-M4F and on x86-64, and how well
# it learns each case on the `authors` preset with the same Algorithm 2 settings as the shipped
# networks' first runs (scripts/train-authors.sh).
#
# Everything runs in a git worktree of this commit (../zerodrive-narrow, or $NARROW_TREE), built
# with the widths' build-time knob (core/src/network/layers.rs, `width`), so this checkout's
# builds and results are left alone; the outputs are copied to results/narrow/. Steps:
#   1. build the trainer with zero weights baked (no weights file of these widths exists yet);
#   2. train: `train --case <case> --model authors --samples $SAMPLES --seed 1 --eval-beliefs
#      omniscient` into <worktree>/runs/narrow-authors-<case> (resumable: run the script again);
#   3. choose a snapshot on the validation seed 8000 (`select --from 100000`), as for the
#      shipped networks;
#   4. exit case only: bake the chosen snapshot into every weights slot of both presets (the
#      firmware replays a `paper-text` exit log, and its counts need a network of these widths
#      there) and run scripts/target-m4.sh and scripts/callgrind.sh on that build;
#   5. exit case only: that build on the 100 evaluation episodes (seed 1), int8, omniscient
#      (target/release/zerodrive, which step 4's recording built with the snapshot baked).
# Hours on 2 cores (the exit run ≈ 1 h at 16/32/16); not part of CI.
#   scripts/narrow-network.sh                       # exit, 16/32/16, 180 000 samples
#   scripts/narrow-network.sh continuous            # 150 000 samples
#   SLOT=16 DENSE=64 HEAD=32 scripts/narrow-network.sh
set -euo pipefail
cd "$(dirname "$0")/.."
main=$(pwd)
export ZERODRIVE_SLOT_WIDTH=${SLOT:-16} ZERODRIVE_DENSE_WIDTH=${DENSE:-32} ZERODRIVE_HEAD_WIDTH=${HEAD:-16}
case="${1:-exit}"
case "$case" in
  exit) samples=${SAMPLES:-180000} ;;
  continuous) samples=${SAMPLES:-150000} ;;
  *) echo "usage: scripts/narrow-network.sh [exit|continuous]" >&2; exit 2 ;;
esac
tree=${NARROW_TREE:-$main/../zerodrive-narrow}
name="${ZERODRIVE_SLOT_WIDTH}-${ZERODRIVE_DENSE_WIDTH}-${ZERODRIVE_HEAD_WIDTH}"
out="$main/results/narrow/$name/$case"
[ -d "$tree" ] || git worktree add --detach "$tree" HEAD
cd "$tree"
run=runs/narrow-authors-$case
mkdir -p runs target/narrow-empty-weights target/narrow-weights/authors

echo "== 1. the trainer, widths $name, zero weights baked"
ZERODRIVE_WEIGHTS_DIR=$PWD/target/narrow-empty-weights ZERODRIVE_BOOTSTRAP_WEIGHTS=1 \
  cargo build --release -q --features train
bin=target/narrow-zerodrive
cp target/release/zerodrive "$bin"

echo "== 2. training ($samples samples)"
resume=()
[[ -f "$run/checkpoint.safetensors" ]] && resume=(--resume)
"$bin" train --case "$case" --model authors --out "$run" --samples "$samples" --seed 1 \
  --eval-beliefs omniscient "${resume[@]}"

echo "== 3. choosing on the validation seed"
[[ -f "$run/selection.json" ]] || "$bin" select --run "$run" --from 100000
chosen=$(python3 -c "import json; print(json.load(open('$run/selection.json'))['chosen'])")
snapshot="$run/network-$chosen.safetensors"

mkdir -p "$out"
cp "$run"/{evaluations.csv,progress.csv,selection.json} "$snapshot" "$out/"
[ "$case" = exit ] || { echo "== results in $out"; exit 0; }

echo "== 4. counts with snapshot $chosen in every slot"
for slot in exit continuous authors/exit authors/continuous; do
  cp "$snapshot" "target/narrow-weights/$slot.safetensors"
done
export ZERODRIVE_WEIGHTS_DIR=$PWD/target/narrow-weights
scripts/target-m4.sh > "$run/target-m4.txt" 2>&1
scripts/callgrind.sh > "$run/callgrind.txt" 2>&1

cp "$run"/{target-m4.txt,callgrind.txt} "$out/"

echo "== 5. the chosen snapshot on the evaluation episodes (int8, omniscient)"
eval_out="$out/mcts-nn-exit-omniscient-i8-n2000.json"
[ -s "$eval_out" ] || target/release/zerodrive eval --case exit --agent mcts-nn --episodes 100 \
  --seed 1 --iterations 2000 --belief omniscient --net i8 --model authors --json > "$eval_out"
echo "== results in $out"
