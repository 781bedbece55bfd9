#!/usr/bin/env bash
# Retrains both cases on the `authors` model preset (M9), the same Algorithm 2 settings as the
# shipped paper-text networks (RESULTS.md "Training") except that the periodic evaluations run
# omniscient only (the particle filter on the authors' 19-car roads made them a third of the run;
# the chosen network is evaluated with it afterwards). Resumable: run it again after a kill and
# each case continues from its last checkpoint; raise EXIT_SAMPLES / CONTINUOUS_SAMPLES to
# continue a finished run further. Runs for hours on 2 cores; not part of CI.
#   scripts/train-authors.sh            # both cases, exit first
#   scripts/train-authors.sh continuous # one case
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --features train
# A copy, so that rebuilding the tree while this runs for hours cannot change the model mid-way.
bin=target/train-authors-zerodrive
cp target/release/zerodrive "$bin"
cases=("${@:-exit continuous}")
for case in ${cases[@]}; do
  case "$case" in
    exit) samples=${EXIT_SAMPLES:-150000} ;;
    continuous) samples=${CONTINUOUS_SAMPLES:-150000} ;;
    *) echo "unknown case $case" >&2; exit 2 ;;
  esac
  out="runs/authors-$case"
  resume=()
  [[ -f "$out/checkpoint.safetensors" ]] && resume=(--resume)
  echo "== $case: $bin train --case $case --model authors --out $out --samples $samples --seed 1 --eval-beliefs omniscient ${resume[*]}"
  "$bin" train --case "$case" --model authors --out "$out" --samples "$samples" --seed 1 --eval-beliefs omniscient "${resume[@]}"
done
