#!/usr/bin/env bash
# The whole evaluation of one model preset (MODEL, default authors), every step in the order
# the later ones read the earlier ones' files. Each step keeps an existing result file, so:
#   - after a kill, running it again goes on where it stopped;
#   - to rerun a preset after a change that moves its results (a new network, a model change),
#     delete its result files first (for `authors`: the JSONs under results/authors/ but
#     first-exit-network/), then run this.
# Steps: the rule-based baselines (scripts/baselines.sh, which always reruns: 2 min); standard
# MCTS at n = 2000, omniscient and pf (eval-belief.sh), and on `paper-text` also true-state
# (eval-mcts.sh); MCTS/NN at n = 2000, int8 omniscient and pf, f32 omniscient (eval-trained.sh);
# the sweeps over n of both agents (sweep.sh; the n = 2000 point is the same command as the
# omniscient n = 2000 file above, so that file is copied instead of run again); both scenarios
# (scenarios.sh); the compact-node comparisons (compact.sh); the figures (figures.sh).
# Not part of CI: on 2 cores a whole preset takes hours (each script's own estimate is in its
# header and in RESULTS.md). What it does not rerun: training (scripts/train-authors.sh) and the
# Cortex-M4F counts (scripts/target-m4.sh [--model authors] > results/target-m4[-authors].txt).
#   scripts/reproduce.sh                    # authors
#   MODEL=paper-text scripts/reproduce.sh
set -euo pipefail
cd "$(dirname "$0")/.."
model="${MODEL:-authors}"
case "$model" in authors|paper-text) ;; *) echo "MODEL must be authors or paper-text, not '$model'" >&2; exit 2 ;; esac
res=results; [ "$model" = paper-text ] || res="results/$model"
export MODEL="$model"

step() { echo; echo "== $(date +%T) $*"; "$@"; }

# sweep_from <case> <agent> <omniscient n = 2000 file>: the sweep, its n = 2000 point copied.
sweep_from() {
  local n2000="$res/sweep/$1-$2-n2000.json"
  mkdir -p "$res/sweep"
  if [ ! -s "$n2000" ] && [ -s "$3" ]; then cp "$3" "$n2000"; echo "copied $3 to $n2000"; fi
  step scripts/sweep.sh "$1" "$2"
}

echo "== $(date +%T) scripts/baselines.sh (its JSON lines are in $res/baselines/)"
scripts/baselines.sh > /dev/null
step scripts/eval-belief.sh
if [ "$model" = paper-text ]; then step scripts/eval-mcts.sh; fi
step scripts/eval-trained.sh exit
step scripts/eval-trained.sh continuous
for c in exit continuous; do
  sweep_from "$c" mcts-nn "$res/mcts-nn-$c-omniscient-i8-n2000.json"
  sweep_from "$c" mcts "$res/mcts-$c-omniscient-n2000.json"
done
step scripts/scenarios.sh
step scripts/compact.sh mcts-nn
step scripts/compact.sh sweep
step scripts/compact.sh mcts
step scripts/figures.sh
echo; echo "== $(date +%T) done: the $model results are in $res/ (git status shows what moved)"
