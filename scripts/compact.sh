#!/usr/bin/env bash
# The compact tree nodes (`--nodes compact`, the 512 KiB controller's; lossy) against the exact
# ones on the 100 evaluation episodes (seed 1): each run is the exact run's command with
# `--nodes compact`, written under <results>/compact/ with the exact file's name, then compared
# episode by episode with `zerodrive compare` (paired speed difference, compact − exact) and by
# exit success. The exact files are the reproduction's own (scripts/eval-trained.sh,
# scripts/eval-belief.sh, scripts/sweep.sh); a missing one is reported, not made here.
# MODEL=authors (the default) reads and writes under results/authors/, MODEL=paper-text under
# results/. An existing compact file is kept (delete it to rerun).
#
#   scripts/compact.sh mcts-nn    # MCTS/NN int8, n = 2000, both cases, omniscient and pf
#   scripts/compact.sh sweep      # MCTS/NN int8, omniscient, both cases, n = 1 … 2000
#   scripts/compact.sh mcts       # standard MCTS, n = 2000, both cases, omniscient and pf
#   scripts/compact.sh compare    # only the comparisons of whatever compact files exist
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/eval-env.sh
mkdir -p "$res/compact/sweep"
ns=(1 3 10 30 100 300 1000 2000)

# run <compact file> <eval arguments…>: the compact run, unless its file exists.
run() {
  local out="$1"; shift
  if [ -s "$out" ]; then echo "keeping $out"; return; fi
  "$bin" eval --episodes 100 --seed 1 --model "$model" --nodes compact --json "$@" > "$out.tmp"
  mv "$out.tmp" "$out"
  echo "wrote $out"
}

# A JSON number field of an eval file (the files are one object of flat fields first).
field() { { grep -o "\"$2\": *[-0-9.e]*" "$1" || true; } | head -1 | sed 's/.*: *//'; }

# compare <compact file> <exact file>
compare() {
  local c="$1" e="$2"
  [ -s "$c" ] || return 0
  if [ ! -s "$e" ]; then echo "$c: no exact file $e to compare with"; return 0; fi
  # An old file without per-episode speeds cannot be paired: say so and go on with the rest.
  "$bin" compare "$c" "$e" || echo "  $c: not paired with $e"
  local sc se
  sc=$(field "$c" success_rate); se=$(field "$e" success_rate)
  [ -z "$sc" ] || echo "  exit success compact $sc, exact $se"
}

what="${1:-compare}"
for case_ in exit continuous; do
  case "$what" in
    mcts-nn)
      for b in omniscient pf; do
        run "$res/compact/mcts-nn-$case_-$b-i8-n2000.json" --case "$case_" --agent mcts-nn \
          --iterations 2000 --belief "$b" --net i8
      done ;;
    sweep)
      for n in "${ns[@]}"; do
        run "$res/compact/sweep/$case_-mcts-nn-n$n.json" --case "$case_" --agent mcts-nn \
          --iterations "$n" --belief omniscient
      done ;;
    mcts)
      for b in omniscient pf; do
        run "$res/compact/mcts-$case_-$b-n2000.json" --case "$case_" --agent mcts \
          --iterations 2000 --belief "$b"
      done ;;
    compare) ;;
    *) echo "usage: scripts/compact.sh mcts-nn|sweep|mcts|compare" >&2; exit 2 ;;
  esac
done
echo "compact − exact ($model):"
for case_ in exit continuous; do
  for b in omniscient pf; do
    compare "$res/compact/mcts-nn-$case_-$b-i8-n2000.json" "$res/mcts-nn-$case_-$b-i8-n2000.json"
    compare "$res/compact/mcts-$case_-$b-n2000.json" "$res/mcts-$case_-$b-n2000.json"
  done
  for n in "${ns[@]}"; do
    compare "$res/compact/sweep/$case_-mcts-nn-n$n.json" "$res/sweep/$case_-mcts-nn-n$n.json"
  done
done
