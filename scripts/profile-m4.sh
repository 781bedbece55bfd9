#!/usr/bin/env bash
# Where the time goes on the Cortex-M4F: a sampling profile of the firmware that
# scripts/target-m4.sh built (tests/cortex-m4, exact nodes), run under QEMU with -icount as
# there. gdb attaches to QEMU's gdb stub, and this script interrupts it every few milliseconds
# of host time and records the program counter: under -icount the host time is close to
# proportional to guest instructions, so the shares approximate instruction shares (a sample,
# not a count — a few hundred samples give ±2–3 points; the counts in results/target-m4.txt are
# the measurement). Prints the functions by share of samples.
# Installs gdb-multiarch with apt-get if it is missing. Run scripts/target-m4.sh first.
#
# With --lines, the samples are also attributed to source lines (arm-none-eabi-addr2line, the
# innermost inlined frame), which is what finds the hot spots inside an inlined forward pass.
#
# Usage: scripts/profile-m4.sh [samples] [--lines]   (default 600, about a minute)
set -euo pipefail
cd "$(dirname "$0")/.."
samples=${1:-600}
lines=${2:-}
. scripts/m4-gdb.sh
{
  echo "set pagination off"
  echo "set confirm off"
  echo "set print asm-demangle on"
  echo "target remote :$port"
  for _ in $(seq "$samples"); do
    echo "continue"
    echo "info symbol \$pc"
    echo "printf \"pc=%x\\n\", \$pc"
  done
  echo "kill"
} > "$work/cmds.gdb"
start_qemu
gdb-multiarch -q -batch -x "$work/cmds.gdb" "$elf" > "$work/gdb.log" 2>&1 &
gdb_pid=$!
sleep 2
# Each SIGINT stops the target; gdb prints the symbol and continues with the next command.
for _ in $(seq $((samples + 20))); do
  sleep 0.01
  kill -INT "$gdb_pid" 2> /dev/null || break
done
wait "$gdb_pid" 2> /dev/null || true
got=$(grep -c " in section " "$work/gdb.log" || true)
echo "samples: $got (firmware $elf, QEMU mps2-an386 -icount)"
grep " in section " "$work/gdb.log" \
  | sed -E 's/ \+ [0-9]+ in section.*//; s/ in section.*//; s/::h[0-9a-f]{16}$//' \
  | sort | uniq -c | sort -rn \
  | awk -v n="$got" '{ c = $1; $1 = ""; printf "%5.1f %%  %s\n", 100 * c / n, substr($0, 2) }' \
  | head -30
if [ "$lines" = --lines ]; then
  echo
  echo "by source line (the innermost inlined frame in this repository's code):"
  root=$(pwd)
  sed -n 's/^pc=\([0-9a-f]*\)$/0x\1/p' "$work/gdb.log" > "$work/pcs"
  # -a prints each address before its chain of inlined frames (innermost first): keep the first
  # frame under the repository, or the innermost one if none is.
  arm-none-eabi-addr2line -a -i -e "$elf" < "$work/pcs" \
    | awk -v root="$root/" '
        /^0x/ { if (pc != "") print pick; pc = $0; pick = ""; first = ""; next }
        { if (first == "") { first = $0; pick = $0 } if (!found[pc] && index($0, root) == 1) { pick = $0; found[pc] = 1 } }
        END { if (pc != "") print pick }' \
    | sed -E "s#^$root/##; s/ \(discriminator [0-9]+\)//" \
    | sort | uniq -c | sort -rn \
    | awk -v n="$got" '{ printf "%5.1f %%  %s\n", 100 * $1 / n, $2 }' \
    | head -40
fi
