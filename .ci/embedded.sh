#!/usr/bin/env bash
# The embedded program's CI (issue 18): builds `embedded/` for thumbv7em-none-eabihf and
# for the host, runs it under QEMU's `netduinoplus2` (an STM32F405 Cortex-M4F) with a
# timeout and natively, requires the two reports to be equal line for line (episode
# lengths, mapping usage, weight digests), checks that a bad configuration exits non-zero
# with the core's typed error, and prints the RAM line: static RAM from the linker's
# sections and the stack peak measured by painting, against the board's SRAM.
# Without qemu-system-arm (and no way to install it) the emulated part is SKIPPED loudly.
# Exit status: 0 passed, 2 skipped (for .ci/run to list), anything else failed.
set -uo pipefail
cd "$(dirname "$0")/.."
step() { printf '\n=== embedded: %s\n' "$*"; }
skip() { printf '\n!!!!!!!! SKIPPED: %s !!!!!!!!\n' "$*" >&2; }
die() { printf '\n######## FAILED: %s ########\n' "$*" >&2; exit 1; }

target=thumbv7em-none-eabihf
tdir="${EMBEDDED_TARGET_DIR:-$PWD/embedded/target}"
timeout_s="${EMBEDDED_TIMEOUT:-600}"
# Cargo reads embedded/.cargo/config.toml (the linker script, the QEMU runner) only when
# run from inside embedded/.
ecargo() { (cd embedded && cargo "$@"); }
elf="$tdir/$target/release/td-transfer-embedded"
qemu=(qemu-system-arm -machine netduinoplus2 -cpu cortex-m4 -nographic -monitor none
  -serial none -semihosting-config enable=on,target=native -kernel)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

step "toolchain: $target"
if ! rustup target list --installed 2>/dev/null | grep -qx "$target"; then
  rustup target add "$target" || { skip "rustup target add $target failed: embedded not built"; exit 2; }
fi

step "format and clippy (board and host)"
ecargo fmt -- --check || die "cargo fmt (embedded)"
ecargo clippy --target-dir "$tdir" --target "$target" -- -D warnings ||
  die "clippy (embedded, $target)"
ecargo clippy --target-dir "$tdir" -- -D warnings ||
  die "clippy (embedded, host)"

step "build: the board program and the host runner"
ecargo build --target-dir "$tdir" --release --target "$target" ||
  die "build for $target"
ecargo build --target-dir "$tdir" --release || die "host build"

step "native run"
"$tdir/release/td-transfer-embedded" >"$work/native.txt" || die "the native run failed"
cat "$work/native.txt"

if ! command -v qemu-system-arm >/dev/null; then
  echo "installing qemu-system-arm"
  if command -v apt-get >/dev/null; then
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
        apt-get install -y -qq --no-install-recommends qemu-system-arm; } >"$work/apt.log" 2>&1 ||
      tail -5 "$work/apt.log"
  fi
fi
if ! command -v qemu-system-arm >/dev/null; then
  skip "qemu-system-arm is not installed and could not be installed: the emulated run and its comparison with the native run were NOT done"
  exit 2
fi
qemu-system-arm --version | head -1

step "emulated run (netduinoplus2, timeout ${timeout_s} s)"
start=$(date +%s)
timeout "$timeout_s" "${qemu[@]}" "$elf" >"$work/board.txt" 2>"$work/board.err"
rc=$?
cat "$work/board.txt"
[ "$rc" = 0 ] || { cat "$work/board.err"; die "the board program exited with status $rc (124: timeout)"; }
echo "(emulated in $(($(date +%s) - start)) s)"

step "the board's report equals the native one"
grep -v '^RAM: ' "$work/board.txt" >"$work/board-report.txt"
diff "$work/native.txt" "$work/board-report.txt" || die "the emulated run differs from the native run"
echo "identical: $(wc -l <"$work/native.txt") lines (episode lengths, usage, weight digests)"

step "RAM"
# Static RAM: the SRAM sections (.data, .bss, .uninit) of the linked program.
static=0
while read -r name size; do
  printf '  %-8s %6d B\n' "$name" $((16#$size))
  static=$((static + 16#$size))
done < <(readelf -SW "$elf" | sed 's/^ *\[ *[0-9]*\] *//' | awk '$1 ~ /^\.(data|bss|uninit)$/ { print $1, $5 }')
ram_line=$(grep '^RAM: ' "$work/board.txt") || die "no RAM line from the board"
peak=$(sed -n 's/.*stack peak \([0-9]*\) B.*/\1/p' <<<"$ram_line")
board_static=$(sed -n 's/^RAM: static \([0-9]*\) B.*/\1/p' <<<"$ram_line")
[ "$static" = "$board_static" ] || die "linker sections give $static B of statics, the board $board_static B"
total=$((128 * 1024))
[ $((static + peak)) -le "$total" ] || die "statics + stack exceed the SRAM"
printf 'RAM: static %d B, stack peak %d B of %d KiB (%d B free)\n' \
  "$static" "$peak" $((total / 1024)) $((total - static - peak))

step "a bad configuration: the core's typed error and a failure status"
bad_dir="$tdir/bad-config"
ecargo build --target-dir "$bad_dir" --release --target "$target" \
  --features bad-config || die "build with bad-config"
timeout 120 "${qemu[@]}" "$bad_dir/$target/release/td-transfer-embedded" >"$work/bad.txt" 2>&1
rc=$?
cat "$work/bad.txt"
[ "$rc" != 0 ] && [ "$rc" != 124 ] || die "the bad configuration exited with status $rc"
grep -q '^error: parameter `table bits` is invalid' "$work/bad.txt" || die "no typed error line"
echo "bad configuration: status $rc, typed error printed"
