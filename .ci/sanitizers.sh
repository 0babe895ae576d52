#!/usr/bin/env bash
# Sanitizers and valgrind for the C ABI: run from a clean clone as `bash .ci/sanitizers.sh`
# (.ci/ffi.sh runs it after its own checks).
#
# 1. The C and C++ hosts (examples/c, examples/cpp) are compiled with
#    -fsanitize=address,undefined -fno-omit-frame-pointer against the release static library
#    (cargo build -p td-transfer-ffi --release) and run with leak detection on
#    (ASAN_OPTIONS=detect_leaks=1, UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1). The
#    hosts' own code is instrumented; the Rust library is not, but every heap block it
#    allocates goes through AddressSanitizer's allocator (so leaks, double frees and
#    frees of foreign pointers are caught).
# 2. The uninstrumented hosts run under valgrind memcheck (all four statically linked, the
#    two short ones dynamically linked too): any memory error or leak of any kind fails.
# 3. The ffi crate's own tests, which call every extern "C" function the way C does and
#    also take the paths the hosts never take (NULL and misaligned pointers, wrong
#    lengths, NaN, corrupt snapshots, a panic caught at the boundary), run under valgrind
#    memcheck (any error, or a definite or indirect leak, fails; the test harness's own
#    threads leave "possibly lost" blocks), and, when the nightly toolchain has rust-src,
#    once more built with -Zsanitizer=address for the Rust code itself (std included,
#    through -Zbuild-std).
#
# Environment: FFI_EPISODES="SOURCE TARGET" (default "50 30") and
# FFI_KEEPAWAY_EPISODES="SOURCE TARGET" (default "600 300") as in .ci/ffi.sh;
# SANITIZERS_RUST_ASAN=0 skips step 3's AddressSanitizer build (the slowest part, as it
# rebuilds std).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }
skipped=()
skip() { printf '\n!!! SKIPPED: %s\n' "$*"; skipped+=("$*"); }

read -r -a episodes <<<"${FFI_EPISODES:-50 30}"
read -r -a ka_episodes <<<"${FFI_KEEPAWAY_EPISODES:-600 300}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Installs a Debian package if its command is missing and apt-get can (as root or with
# passwordless sudo); never fails.
ensure() {
  local cmd=$1 pkg=$2
  command -v "$cmd" >/dev/null && return 0
  command -v apt-get >/dev/null || return 0
  if [ "$(id -u)" = 0 ]; then
    { apt-get update -qq && apt-get install -y -qq "$pkg"; } || true
  elif command -v sudo >/dev/null && sudo -n true 2>/dev/null; then
    { sudo -n apt-get update -qq && sudo -n apt-get install -y -qq "$pkg"; } || true
  fi
}

step "toolchain"
ensure gcc gcc
ensure g++ g++
gcc --version | head -1
g++ --version | head -1

step "build the ffi crate (release)"
cargo build -p td-transfer-ffi --release
lib=${CARGO_TARGET_DIR:-target}/release
[ -f "$lib/libtd_transfer.a" ]
[ -f "$lib/libtd_transfer.so" ]
# The loader looks for the SONAME, libtd_transfer.so.MAJOR: give the build tree its link.
so_major=$(sed -n '/^\[workspace.package\]/,/^\[/s/^version *= *"\([0-9]*\)\..*"/\1/p' Cargo.toml)
ln -sfn libtd_transfer.so "$lib/libtd_transfer.so.$so_major"

warn=(-Wall -Wextra -Wpedantic -Werror)
sys_libs=(-lpthread -ldl -lm)
cc_c() { gcc -std=c11 "${warn[@]}" -Iinclude "$@"; }
cc_cpp() { g++ -std=c++17 "${warn[@]}" -Iinclude "$@"; }
bin=$work/bin
mkdir -p "$bin"

hosts_c=(mc_transfer golden_tiles)
hosts_cpp=(mc_demo keepaway_smdp)

step "compile the hosts with AddressSanitizer + UBSan, and plain for valgrind"
san=(-O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
for h in "${hosts_c[@]}"; do
  cc_c "${san[@]}" "examples/c/$h.c" -o "$bin/$h-asan" "$lib/libtd_transfer.a" "${sys_libs[@]}"
  cc_c -O2 -g "examples/c/$h.c" -o "$bin/$h-static" "$lib/libtd_transfer.a" "${sys_libs[@]}"
  cc_c -O2 -g "examples/c/$h.c" -o "$bin/$h-dynamic" -L"$lib" -ltd_transfer
done
for h in "${hosts_cpp[@]}"; do
  cc_cpp "${san[@]}" "examples/cpp/$h.cpp" -o "$bin/$h-asan" "$lib/libtd_transfer.a" "${sys_libs[@]}"
  cc_cpp -O2 -g "examples/cpp/$h.cpp" -o "$bin/$h-static" "$lib/libtd_transfer.a" "${sys_libs[@]}"
  cc_cpp -O2 -g "examples/cpp/$h.cpp" -o "$bin/$h-dynamic" -L"$lib" -ltd_transfer
done

# Runs the four hosts with the prefix command "$@" and binary suffix $suffix.
run_hosts() {
  local suffix=$1
  shift
  "$@" "$bin/golden_tiles-$suffix" tests/data
  "$@" "$bin/mc_transfer-$suffix" "${episodes[@]}" 1 "$work/source-$suffix.tdtq"
  "$@" "$bin/mc_transfer-$suffix" "${episodes[@]}" 1 "$work/source-$suffix.tdtq" zero visited random
  "$@" "$bin/mc_demo-$suffix" "${episodes[@]}" 1
  mkdir -p "$work/keepaway-$suffix"
  "$@" "$bin/keepaway_smdp-$suffix" "${ka_episodes[@]}" 1 "$work/keepaway-$suffix"
  "$@" "$bin/keepaway_smdp-$suffix" 60 30 1 "$work/keepaway-$suffix" 0 server
}

step "run the hosts under AddressSanitizer + UBSan (leak detection on)"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:halt_on_error=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 run_hosts asan

step "the ffi crate's tests (every extern \"C\" function as C calls it)"
# --no-run prints the test binary's path; the harness is then run directly.
cargo test -p td-transfer-ffi --no-run 2>"$work/ffi-build.log" || { cat "$work/ffi-build.log"; exit 1; }
ffi_tests=$(sed -n 's/.*Executable unittests src\/lib.rs (\(.*\))$/\1/p' "$work/ffi-build.log" | head -1)
[ -x "$ffi_tests" ] || { cat "$work/ffi-build.log"; echo "no ffi test binary found" >&2; exit 1; }

ensure valgrind valgrind
if command -v valgrind >/dev/null; then
  step "run the hosts under valgrind (static and dynamic)"
  vg=(valgrind -q --error-exitcode=1 --leak-check=full --show-leak-kinds=all --errors-for-leak-kinds=all
      --suppressions=.ci/valgrind.supp)
  run_hosts static "${vg[@]}"
  # Dynamically linked: the two short hosts (the library's code is the same).
  export LD_LIBRARY_PATH="$lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  "${vg[@]}" "$bin/golden_tiles-dynamic" tests/data
  "${vg[@]}" "$bin/mc_demo-dynamic" "${episodes[@]}" 2

  step "run the ffi crate's tests under valgrind"
  valgrind -q --error-exitcode=1 --leak-check=full --show-leak-kinds=definite,indirect \
    --errors-for-leak-kinds=definite,indirect "$ffi_tests" --test-threads=2
else
  skip "valgrind is not installed and apt-get could not install it"
fi

step "the ffi crate's tests with the Rust code under AddressSanitizer (nightly, -Zbuild-std)"
if [ "${SANITIZERS_RUST_ASAN:-1}" = 0 ]; then
  skip "SANITIZERS_RUST_ASAN=0: Rust AddressSanitizer build not run"
elif cargo +nightly --version >/dev/null 2>&1 &&
  rustup +nightly component list --installed 2>/dev/null | grep -q '^rust-src'; then
  host=$(rustc -vV | sed -n 's/^host: //p')
  RUSTFLAGS="-Zsanitizer=address" ASAN_OPTIONS=detect_leaks=1 \
    cargo +nightly test -Zbuild-std --target "$host" -p td-transfer-ffi --target-dir target/asan
else
  skip "no nightly toolchain with rust-src (rustup component add rust-src --toolchain nightly): Rust AddressSanitizer build not run"
fi

if [ ${#skipped[@]} -gt 0 ]; then
  printf '\nsanitizers.sh passed, but SKIPPED:\n'
  printf '  - %s\n' "${skipped[@]}"
else
  printf '\nsanitizers.sh passed.\n'
fi
