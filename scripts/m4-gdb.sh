# Sourced by scripts/profile-m4.sh and scripts/trace-m4.sh: the firmware that scripts/target-m4.sh
# built (exact nodes), gdb-multiarch (installed with apt-get if missing), and QEMU started halted
# with its gdb stub — the same machine and clock as the firmware's runner
# (tests/cortex-m4/.cargo/config.toml). Defines `elf`, `work` (a temporary folder, removed on
# exit with QEMU) and `port`.
elf=tests/cortex-m4/target/thumbv7em-none-eabihf/release/zerodrive-cortex-m4
if [ ! -f "$elf" ]; then
  echo "no firmware at $elf: run scripts/target-m4.sh first" >&2
  exit 2
fi
if ! command -v gdb-multiarch > /dev/null; then
  sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends gdb-multiarch > /dev/null
fi
work=$(mktemp -d)
trap 'pkill -P $$ 2> /dev/null || true; rm -rf "$work"' EXIT
port=$((20000 + RANDOM % 20000))

# Starts the firmware under QEMU, halted until gdb attaches on $port.
start_qemu() {
  qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native -icount shift=5,align=off,sleep=off \
    -kernel "$elf" -gdb "tcp::$port" -S > "$work/qemu.log" 2>&1 &
  sleep 1
}
