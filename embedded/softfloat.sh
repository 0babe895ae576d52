#!/usr/bin/env bash
# How much of a learning step on the board is software double precision (issue 18's
# "f32 weights: measure both and decide"). The Cortex-M4F's FPU is single precision
# only, so every f64 add, multiply, divide, compare and conversion is a call into
# compiler-builtins' soft-float routines (`__aeabi_d*`, `__adddf3`, …).
#
# QEMU 7.2 as Debian ships it has no TCG plugins and does not emulate the DWT cycle
# counter, so this counts guest instructions from QEMU's own log: `-d in_asm` gives each
# translated block's instructions, `-d exec,nochain` logs every execution of a block with
# the symbol it lies in. The log is streamed through a FIFO into awk, never stored.
# A short run (TDT_MAX_STEPS steps per episode, one source and one target episode) is
# profiled twice, without and with the target episode, so the target's Value-Addition
# steps are measured apart from the source's plain Sarsa(λ) steps. The figures are
# instructions, not cycles (QEMU has no timing model): the soft-float routines' share of
# them bounds what an all-f32 learner on the FPU could save.
#
# Usage: bash embedded/softfloat.sh [max steps per episode, default 200]
set -euo pipefail
cd "$(dirname "$0")"
steps="${1:-200}"
target=thumbv7em-none-eabihf
tdir="$PWD/target/softfloat"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# profile EPISODES_TARGET: prints "steps instructions soft-float libm" for one source episode and
# EPISODES_TARGET target episodes of at most $steps steps.
profile() {
  local dir="$tdir/t$1"
  TDT_MAX_STEPS="$steps" TDT_SOURCE_EPISODES=1 TDT_TARGET_EPISODES="$1" \
    cargo build -q --release --target "$target" --target-dir "$dir" >&2
  local elf="$dir/$target/release/td-transfer-embedded"
  rm -f "$work/fifo"
  mkfifo "$work/fifo"
  awk -f - "$work/fifo" >"$work/counts" <<'AWK' &
    # A translated block: its guest instructions, keyed by its first address.
    /^IN:/ { inblock = 1; start = ""; next }
    inblock && /^0x[0-9a-f]+:/ {
      if (start == "") start = substr($1, 3, 8)
      n[start]++
      next
    }
    inblock && !/^0x/ { inblock = 0 }
    # An execution of a block: "Trace 0: host [cs_base/pc/flags/cflags] symbol".
    /^Trace / {
      split($4, f, "/")
      pc = f[2]
      sym = $5
      total += n[pc]
      # compiler-builtins' double-precision routines: the __aeabi_* entry points
      # and the internal functions they jump to.
      if (sym ~ /^__aeabi_(d|i2d|ui2d|l2d|ul2d|f2d)/ || sym ~ /compiler_builtins.*float/) {
        soft += n[pc]
      } else if (sym ~ /libm/) {
        libm += n[pc]
      }
    }
    END { printf "%d %d %d\n", total, soft, libm }
AWK
  local awk_pid=$!
  qemu-system-arm -machine netduinoplus2 -cpu cortex-m4 -nographic -monitor none \
    -serial none -semihosting-config enable=on,target=native \
    -d in_asm,exec,nochain -D "$work/fifo" -kernel "$elf" >"$work/out$1"
  wait "$awk_pid"
  # Steps: the episode lengths the program printed.
  local n
  n=$(awk '/^(source|target):/ { for (i = 2; i <= NF; i++) s += $i } END { print s }' "$work/out$1")
  echo "$n $(cat "$work/counts")"
}

read -r s0 t0 f0 m0 < <(profile 0)
read -r s1 t1 f1 m1 < <(profile 1)
ds=$((s1 - s0)) dt=$((t1 - t0)) df=$((f1 - f0)) dm=$((m1 - m0))
echo "source MC2D Sarsa(λ), $s0 steps (with start-up and the report): $((t0 / s0)) instructions/step," \
  "soft-float f64 routines $((1000 * f0 / t0 / 10)).$((1000 * f0 / t0 % 10))%, libm $((1000 * m0 / t0 / 10)).$((1000 * m0 / t0 % 10))%"
echo "target MC3D Value-Addition over 7 mappings, $ds steps: $((dt / ds)) instructions/step," \
  "soft-float f64 routines $((1000 * df / dt / 10)).$((1000 * df / dt % 10))%, libm $((1000 * dm / dt / 10)).$((1000 * dm / dt % 10))%"
