#!/usr/bin/env bash
# The deployed controller on an emulated Cortex-M4F (QEMU mps2-an386), from a clean checkout:
#   1. installs the rustup target thumbv7em-none-eabihf and, with apt-get, qemu-system-arm and
#      binutils-arm-none-eabi if they are missing;
#   2. builds the C ABI (zerodrive-capi) as a no_std staticlib for the target;
#   3. records a HIL log on the host (exit case, MCTS/NN on the int8 network with the particle
#      filter, n = 2000, one episode of seed 1, the `paper-text` preset unless --model says
#      otherwise) — or takes the one given with --log;
#   4. builds the firmware tests/cortex-m4 with that log baked in, checks that the static
#      controller sits in .bss (no flash copy), and prints flash and RAM;
#   5. runs it under QEMU with -icount: every frame's decision must be bit-identical to the
#      host's (the firmware exits non-zero otherwise), and it prints instruction counts;
#   6. without --log, does 3–5 again with a log recorded by the compact-node controller
#      (`record --nodes compact`): the firmware then runs CompactPaperController with RAM limited
#      to 512 KiB, so the link fails if controller, statics and stack do not fit.
# If `rustup target add` cannot reach its server, the check prints one SKIPPED line and exits 0;
# every other failure fails.
#
# Usage: scripts/target-m4.sh [--log file.zdlog] [--seed S] [--iterations N] [--model M]
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
log=""; seed=1; iterations=2000; model=paper-text
while [ $# -gt 0 ]; do
  case "$1" in
    --log) log="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --iterations) iterations="$2"; shift 2 ;;
    --model) model="$2"; shift 2 ;;
    *) echo "usage: $0 [--log file.zdlog] [--seed S] [--iterations N] [--model M]" >&2; exit 2 ;;
  esac
done

echo "== target thumbv7em-none-eabihf"
if ! rustup target list --installed 2>/dev/null | grep -qx thumbv7em-none-eabihf; then
  if ! out=$(rustup target add thumbv7em-none-eabihf 2>&1); then
    echo "$out" | tail -3
    echo "SKIPPED: Cortex-M4F target check — 'rustup target add thumbv7em-none-eabihf' could not reach its server"
    exit 0
  fi
fi

echo "== qemu-system-arm, binutils-arm-none-eabi"
need=()
command -v qemu-system-arm > /dev/null || need+=(qemu-system-arm)
command -v arm-none-eabi-size > /dev/null || need+=(binutils-arm-none-eabi)
if [ ${#need[@]} -gt 0 ]; then
  sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}" > /dev/null
fi
qemu-system-arm --version | head -1

echo "== the C ABI as a no_std static library for the target"
cargo build -q --release -p zerodrive-capi --target thumbv7em-none-eabihf
ls -l target/thumbv7em-none-eabihf/release/libzerodrive_capi.a | awk '{ print "libzerodrive_capi.a: " $5 " B" }'

fw="$root/tests/cortex-m4"
mkdir -p "$fw/target"

# Builds the firmware with the log $1 baked in, checks and prints its sizes, and runs it.
run_firmware() {
  local log=$1
  echo "== building the firmware (log: $log)"
  (cd "$fw" && ZERODRIVE_M4_LOG="$log" cargo build --release -q)
  local elf="$fw/target/thumbv7em-none-eabihf/release/zerodrive-cortex-m4"
  local sizes
  sizes=$(arm-none-eabi-size -A "$elf")
  sec() { echo "$sizes" | awk -v s="$1" '$1 == s { print $2 }'; }
  local vt text ro data bss
  vt=$(sec .vector_table); text=$(sec .text); ro=$(sec .rodata); data=$(sec .data); bss=$(sec .bss)
  echo "flash: $((vt + text + ro + data)) B (.vector_table $vt, .text $text, .rodata $ro, .data $data)"
  echo "RAM (statics): $((data + bss)) B (.data $data, .bss $bss), plus the stack measured below"
  if [ "$data" -gt 1024 ]; then
    echo "FAIL: .data is $data B — the static controller is not all zeros and costs a flash copy"
    exit 1
  fi
  echo "== running under QEMU (mps2-an386, -icount)"
  # The runner is in tests/cortex-m4/.cargo/config.toml; semihosting exit status is the verdict.
  (cd "$fw" && ZERODRIVE_M4_LOG="$log" timeout 1800 cargo run --release -q)
}

if [ -n "$log" ]; then
  run_firmware "$(cd "$(dirname "$log")" && pwd)/$(basename "$log")"
else
  for nodes in exact compact; do
    echo "== recording the HIL log on the host ($nodes nodes)"
    log="$fw/target/m4-drive-$nodes.zdlog"
    # paper-text by default: the preset every M7/M8 count in BENCHMARKS.md was measured on.
    cargo run --release -q -p zerodrive-sim -- record --case exit --agent mcts-nn --net i8 \
      --model "$model" --episodes 1 --seed "$seed" --iterations "$iterations" --nodes "$nodes" --out "$log"
    run_firmware "$log"
  done
fi
echo "target check: ok"
