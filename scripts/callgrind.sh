#!/usr/bin/env bash
# Deterministic instruction counts of one worst-case decision (exit case, full-sensor-range scene,
# four particle-filter updates, then MCTS/NN with n = 2000 on the baked int8 network) under
# valgrind's callgrind: the same binary gives the same counts on any machine, unlike wall time.
# Installs valgrind with apt-get if it is missing. Prints the counts inside the search
# (the 2000 iterations of one decision), inside the four belief updates
# (`ParticleFilter::observe`), and inside the last of them alone: the first seeds every track
# (10 000 draws from the copula), the last is a steady-state update of 20 tracks × 500 particles
# — the update the Cortex-M4F harness reports for the same scene (scripts/target-m4.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v valgrind > /dev/null; then
  (apt-get update -qq && apt-get install -y -qq valgrind) > /dev/null
fi
cargo build --release -q -p zerodrive-sim
out="${TMPDIR:-/tmp}/zerodrive-callgrind"
mkdir -p "$out"
# What gets inlined varies between builds, so the search is counted where it cannot be inlined
# away: the 2000 calls of Tree::iterate (the root's evaluation, one network call, is outside).
for what in "*Tree<St,S>>::iterate" \
            "zerodrive_core::belief::ParticleFilter<_>::observe"; do
  name="${what##*::}"; name="${name%%<*}"
  valgrind --tool=callgrind --callgrind-out-file="$out/$name.out" \
    --toggle-collect="$what" \
    target/release/zerodrive footprint --probe-stack 0 > /dev/null 2> "$out/$name.log"
  ir=$(grep -E '^(summary|totals):' "$out/$name.out" | head -1 | awk '{print $2}')
  echo "$what: $ir instructions"
done
# The same updates again, with a profile dumped after each call: the last file is the last update.
what="zerodrive_core::belief::ParticleFilter<_>::observe"
rm -f "$out"/each.out*
valgrind --tool=callgrind --callgrind-out-file="$out/each.out" \
  --toggle-collect="$what" --dump-after="$what" \
  target/release/zerodrive footprint --probe-stack 0 > /dev/null 2> "$out/each.log"
last=$(ls "$out"/each.out.* | awk -F. '{print $NF, $0}' | sort -n | tail -1 | cut -d' ' -f2-)
ir=$(grep -E '^(summary|totals):' "$last" | head -1 | awk '{print $2}')
echo "$what, the last of the four updates: $ir instructions"
