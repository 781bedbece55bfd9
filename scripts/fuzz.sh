#!/usr/bin/env bash
# Runs every fuzz target in fuzz/ for the given seconds each (default 30) with libFuzzer
# (cargo-fuzz, nightly), debug assertions and overflow checks on. A crash, panic or failed
# assertion fails the script; what the fuzzer finds stays in fuzz/artifacts (git-ignored) and is
# never committed. Installs the nightly toolchain and cargo-fuzz if they are missing; if nightly
# or cargo-fuzz cannot be had, prints one SKIPPED line and exits 0.
#
# Usage: scripts/fuzz.sh [seconds per target] [target ...]
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-30}"; shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(controller model log_and_ecu capi)

if ! rustup run nightly rustc --version > /dev/null 2>&1; then
  if ! rustup toolchain install nightly --profile minimal > /dev/null 2>&1; then
    echo "SKIPPED: fuzzing — the nightly toolchain could not be installed (cargo-fuzz needs it)"
    exit 0
  fi
fi
if ! cargo fuzz --version > /dev/null 2>&1; then
  if ! cargo install cargo-fuzz --locked -q; then
    echo "SKIPPED: fuzzing — cargo-fuzz could not be installed from crates.io"
    exit 0
  fi
fi
cd fuzz
cargo +nightly fuzz build -a > /dev/null 2>&1 || { cargo +nightly fuzz build -a; exit 1; }
for t in "${targets[@]}"; do
  echo "== fuzz $t (${secs} s)"
  log="target/fuzz-$t.log"
  mkdir -p target
  if ! cargo +nightly fuzz run -a "$t" -- -max_total_time="$secs" -print_final_stats=1 > "$log" 2>&1; then
    tail -40 "$log"
    echo "FAIL: fuzz target $t found a crash (artifacts in fuzz/artifacts/$t)"
    exit 1
  fi
  grep -E "^Done|stat::number_of_executed_units" "$log" | tail -2
done
