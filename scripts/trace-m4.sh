#!/usr/bin/env bash
# Exact instruction counts of one call on the Cortex-M4F, by source line: the firmware that
# scripts/target-m4.sh built (tests/cortex-m4, exact nodes) runs under QEMU (the same machine and
# -icount as there), gdb stops at the first call of the function after the firmware's probe of
# it, single-steps the call to its return and records every program counter; each counter is
# then attributed to the innermost inlined frame in this repository's code
# (arm-none-eabi-addr2line -i). Unlike scripts/profile-m4.sh, which samples (and QEMU stops only
# at translation-block boundaries), this counts every instruction of that one call (the total is
# the firmware's own count of it, less the probe loop's overhead), in a few minutes of host time.
#
#   scripts/trace-m4.sh forward           # one int8 forward pass, 20 cars (the firmware's probe)
#   scripts/trace-m4.sh g-step            # one step of the generative model, 20 cars (step_rest)
#   scripts/trace-m4.sh forward-typical   # the same on the typical replayed frame's scene
#   scripts/trace-m4.sh g-step-typical    # (the drive's median vehicle count; what the median costs)
#   scripts/trace-m4.sh iteration         # one whole MCTS iteration of the replayed drive: from
#                                         # the 1001st network call of its first decision to the
#                                         # next (selection, G step, copies, network, backup)
#
# Prints the functions, files, source lines (the top 30; TRACE_LINES=n for more) and call sites
# by instructions, and the instruction mnemonics by count. Installs gdb-multiarch with apt-get
# if it is missing. Run scripts/target-m4.sh first.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
main=tests/cortex-m4/src/main.rs
# gdb stops at the marker's line, then at the first call of the symbol after it: the densest
# scene's probe comes first, the typical frame's second (tests/cortex-m4/src/main.rs).
densest='probe_scene(&counter, "densest scene", last);'
typical='probe_scene(&counter, "typical replayed frame", &f.obs);'
forward="QuantizedNetwork14forward_padded17h"
g_step="GenerativeModel9step_rest17h"
# The search's network call: the pass's shared tail, which is never inlined (forward_pooled,
# once per pass; where LLVM inlines the memo's pass and the evaluator varies between builds).
evaluate="QuantizedNetwork14forward_pooled17h"
# By default one call is traced, to its return; `skip` calls are passed over first, and with
# `to_next` the trace runs to the symbol's next call instead (one iteration per network call).
skip=0; to_next=False
case "${1:-}" in
  iteration) symbol=$evaluate; marker='let observed = observation(&f.obs, f.step)'; skip=1000; to_next=True ;;
  forward) symbol=$forward; marker=$densest ;;
  g-step) symbol=$g_step; marker=$densest ;;
  forward-typical) symbol=$forward; marker=$typical ;;
  g-step-typical) symbol=$g_step; marker=$typical ;;
  *) echo "usage: scripts/trace-m4.sh forward|g-step|forward-typical|g-step-typical|iteration" >&2; exit 2 ;;
esac
. scripts/m4-gdb.sh
address=$(arm-none-eabi-nm "$elf" | grep "$symbol" | grep -v closure | awk '{print $1}' | head -1)
line=$(grep -nF "$marker" "$main" | head -1 | cut -d: -f1)
[ -n "$address" ] && [ -n "$line" ] || { echo "cannot find $symbol or the probe in $main" >&2; exit 2; }
cat > "$work/trace.py" <<PY
import gdb
gdb.execute("set pagination off")
gdb.execute("target remote :$port")
gdb.execute("break main.rs:$line")
gdb.execute("continue")
gdb.execute("delete")
gdb.execute("break *0x$address")
if $skip:
    gdb.execute("ignore \$bpnum $skip")
gdb.execute("continue")
gdb.execute("delete")
ret = int(gdb.parse_and_eval("\$lr")) & ~1
stop = 0x$address if $to_next else ret
with open("$work/pcs", "w") as out:
    for k in range(2_000_000):
        pc = int(gdb.parse_and_eval("\$pc"))
        out.write("%x\n" % pc)
        if pc == stop and k > 0:
            break
        gdb.execute("stepi", to_string=True)
gdb.execute("kill")
PY
start_qemu
gdb-multiarch -q -batch -x "$work/trace.py" "$elf" > "$work/gdb.log" 2>&1 || true
# The last counter is the return address (or the next call's first instruction), outside.
total=$(($(wc -l < "$work/pcs") - 1))
echo "$1: $total instructions in one call (firmware $elf)"
head -n "$total" "$work/pcs" | sort | uniq -c | awk '{print $2, $1}' > "$work/hist"
awk '{print "0x" $1}' "$work/hist" | arm-none-eabi-addr2line -a -i -e "$elf" > "$work/lines"
arm-none-eabi-objdump -d --no-show-raw-insn "$elf" > "$work/dis"
arm-none-eabi-nm -C "$elf" > "$work/syms"
python3 - "$work" "$root/" "$total" <<'PY'
import bisect, collections, os, re, sys
work, root, total = sys.argv[1], sys.argv[2], int(sys.argv[3])
count = {int(a, 16): int(n) for a, n in (l.split() for l in open(f"{work}/hist"))}
frames, pc = {}, None
for l in open(f"{work}/lines").read().splitlines():
    if l.startswith("0x"):
        pc = int(l, 16)
        frames[pc] = []
    elif pc is not None and l:
        frames[pc].append(re.sub(r" \(discriminator \d+\)", "", l))
# Functions the counters fall in (symbols the linker kept: what is not inlined).
symbols = sorted(
    (int(a, 16), name)
    for a, kind, name in (l.split(None, 2) for l in open(f"{work}/syms") if len(l.split(None, 2)) == 3)
    if kind in "tT"
)
starts = [a for a, _ in symbols]
by_function = collections.Counter()
for pc, n in count.items():
    k = bisect.bisect_right(starts, pc) - 1
    by_function[symbols[k][1].strip() if k >= 0 else "?"] += n
print("by function (not inlined):")
for name, n in by_function.most_common(12):
    print(f"{n:8d} {100 * n / total:5.1f} %  {re.sub(r'::h[0-9a-f]{16}$', '', name)}")
# by_site: the same counters by the outermost frame in this repository's code — the line of the
# function the counter lies in (not inlined) that the inlined code was called from, so a helper
# inlined at many call sites is split by call site (e.g. what `Order::of` costs inside the step).
by_line, by_file, by_site = collections.Counter(), collections.Counter(), collections.Counter()
for pc, chain in frames.items():
    ours = [f for f in chain if f.startswith(root)] or chain or ["?"]
    by_line[ours[0].replace(root, "")] += count.get(pc, 0)
    by_site[ours[-1].replace(root, "")] += count.get(pc, 0)
    # The innermost frame's file, whichever crate it is in (libm, compiler-builtins, core).
    inner = (chain or ["?"])[0].rsplit(":", 1)[0]
    by_file[inner.replace(root, "") if inner.startswith(root) else re.sub(r".*/src/", "src/", inner)] += count.get(pc, 0)
print("by file (innermost frame):")
for where, n in by_file.most_common(12):
    print(f"{n:8d} {100 * n / total:5.1f} %  {where}")
print("by source line (innermost inlined frame in this repository's code):")
for where, n in by_line.most_common(int(os.environ.get("TRACE_LINES", "30"))):
    print(f"{n:8d} {100 * n / total:5.1f} %  {where}")
print("by call site (outermost frame in this repository's code):")
for where, n in by_site.most_common(25):
    print(f"{n:8d} {100 * n / total:5.1f} %  {where}")
mnemonic = {}
for l in open(f"{work}/dis"):
    m = re.match(r"\s+([0-9a-f]+):\s+(\S+)", l)
    if m:
        mnemonic[int(m.group(1), 16)] = m.group(2)
by_op = collections.Counter()
for pc, n in count.items():
    by_op[mnemonic.get(pc, "?")] += n
print("by instruction:")
print("  ".join(f"{op} {100 * n / total:.1f} %" for op, n in by_op.most_common(14)))
PY
