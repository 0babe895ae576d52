#!/usr/bin/env bash
# CI for the C ABI: run from a clean clone as `bash .ci/ffi.sh`.
#
# 1. cbindgen 0.29.4 (installed if missing) regenerates the header; any difference from
#    the committed include/td_transfer.h fails.
# 2. The ffi crate is built in release (libtd_transfer.a and libtd_transfer.so).
# 3. The C and C++ hosts are compiled with -Wall -Wextra -Wpedantic -Werror and run,
#    statically and dynamically linked.
# 4. ffi/install.sh installs into a temporary prefix and a host is built with pkg-config.
# 5. .ci/sanitizers.sh: the hosts under AddressSanitizer + UBSan (leak detection on) and
#    under valgrind, and the ffi crate's tests under valgrind and AddressSanitizer.
# 6. .ci/framework.sh: the UT keepaway framework's drop-in agents played through the
#    framework's call sequence, natively, under ASan + UBSan and under valgrind.
#
# Environment: FFI_EPISODES="SOURCE TARGET" (default "50 30") sets the Mountain Car runs,
# FFI_KEEPAWAY_EPISODES="SOURCE TARGET" (default "600 300") the keepaway 3v2 -> 4v3 run.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }
skipped=()
skip() { printf '\n!!! SKIPPED: %s\n' "$*"; skipped+=("$*"); }

CBINDGEN_VERSION=0.29.4
read -r -a episodes <<<"${FFI_EPISODES:-50 30}"
read -r -a ka_episodes <<<"${FFI_KEEPAWAY_EPISODES:-600 300}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

step "cbindgen $CBINDGEN_VERSION"
if ! cbindgen --version 2>/dev/null | grep -qx "cbindgen $CBINDGEN_VERSION"; then
  cargo install cbindgen --version "$CBINDGEN_VERSION" --locked
fi
cbindgen --version

step "the committed header is what cbindgen generates"
cbindgen --quiet --config ffi/cbindgen.toml --crate td-transfer-ffi --output "$work/td_transfer.h"
if ! diff -u include/td_transfer.h "$work/td_transfer.h"; then
  echo "include/td_transfer.h is stale: regenerate it with" >&2
  echo "  cbindgen --config ffi/cbindgen.toml --crate td-transfer-ffi --output include/td_transfer.h" >&2
  exit 1
fi

step "build the ffi crate (release)"
cargo build -p td-transfer-ffi --release
lib=${CARGO_TARGET_DIR:-target}/release
[ -f "$lib/libtd_transfer.a" ]
[ -f "$lib/libtd_transfer.so" ]
# The loader looks for the SONAME, libtd_transfer.so.MAJOR: give the build tree its link.
so_major=$(sed -n '/^\[workspace.package\]/,/^\[/s/^version *= *"\([0-9]*\)\..*"/\1/p' Cargo.toml)
ln -sfn libtd_transfer.so "$lib/libtd_transfer.so.$so_major"
# issue 17, D10: the shared library has the SONAME libtd_transfer.so.MAJOR.
if ! readelf -d "$lib/libtd_transfer.so" | grep -q "(SONAME).*\[libtd_transfer.so.$so_major\]"; then
  echo "libtd_transfer.so has no SONAME libtd_transfer.so.$so_major:" >&2
  readelf -d "$lib/libtd_transfer.so" | grep SONAME >&2 || true
  exit 1
fi

warn=(-Wall -Wextra -Wpedantic -Werror)
sys_libs=(-lpthread -ldl -lm)
cc_c() { gcc -std=c11 "${warn[@]}" -Iinclude "$@"; }
cc_cpp() { g++ -std=c++17 "${warn[@]}" -Iinclude "$@"; }
bin=$work/bin
mkdir -p "$bin"

step "compile the hosts (static and dynamic)"
for kind in static dynamic; do
  if [ "$kind" = static ]; then link=("$lib/libtd_transfer.a" "${sys_libs[@]}"); else link=(-L"$lib" -ltd_transfer); fi
  cc_c -O2 -g examples/c/mc_transfer.c -o "$bin/mc_transfer-$kind" "${link[@]}"
  cc_c -O2 -g examples/c/golden_tiles.c -o "$bin/golden_tiles-$kind" "${link[@]}"
  cc_cpp -O2 -g examples/cpp/mc_demo.cpp -o "$bin/mc_demo-$kind" "${link[@]}"
  cc_cpp -O2 -g examples/cpp/keepaway_smdp.cpp -o "$bin/keepaway_smdp-$kind" "${link[@]}"
done
# Runs the four hosts with the prefix command "$@" and binary suffix $suffix.
run_hosts() {
  local suffix=$1
  shift
  "$@" "$bin/golden_tiles-$suffix" tests/data
  "$@" "$bin/mc_transfer-$suffix" "${episodes[@]}" 1 "$work/source-$suffix.tdtq"
  # A non-default reading, and an unknown name: exit status 2 with the valid names.
  "$@" "$bin/mc_transfer-$suffix" "${episodes[@]}" 1 "$work/source-$suffix.tdtq" zero visited random
  local rc=0
  "$@" "$bin/mc_transfer-$suffix" 3 2 1 "$work/source-$suffix.tdtq" zero seen first \
    >/dev/null 2>"$work/bad-reading-$suffix.txt" || rc=$?
  if ! { [ "$rc" = 2 ] && grep -q 'none, in-source-bounds, visited' "$work/bad-reading-$suffix.txt"; }; then
    echo "mc_transfer with an unknown reading: status $rc, not 2 with the valid names:" >&2
    cat "$work/bad-reading-$suffix.txt" >&2
    return 1
  fi
  "$@" "$bin/mc_demo-$suffix" "${episodes[@]}" 1
  mkdir -p "$work/keepaway-$suffix"
  "$@" "$bin/keepaway_smdp-$suffix" "${ka_episodes[@]}" 1 "$work/keepaway-$suffix"
  # The soccer server's perception (a shorter run), and an unknown perception name: exit
  # status 2 with the valid names.
  "$@" "$bin/keepaway_smdp-$suffix" 60 30 1 "$work/keepaway-$suffix" 0 server
  rc=0
  "$@" "$bin/keepaway_smdp-$suffix" 1 1 1 "$work/keepaway-$suffix" 0 noisy \
    >/dev/null 2>"$work/bad-perception-$suffix.txt" || rc=$?
  if ! { [ "$rc" = 2 ] && grep -q 'full, server' "$work/bad-perception-$suffix.txt"; }; then
    echo "keepaway_smdp with an unknown perception: status $rc, not 2 with the valid names:" >&2
    cat "$work/bad-perception-$suffix.txt" >&2
    return 1
  fi
}

step "run the hosts (static)"
run_hosts static
step "run the hosts (dynamic)"
LD_LIBRARY_PATH="$lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" run_hosts dynamic

step "install with ffi/install.sh and build with pkg-config"
prefix=$work/prefix
bash ffi/install.sh "$prefix"
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
pkg-config --exists td_transfer
[ "$(pkg-config --modversion td_transfer)" = "$(sed -n '/^\[workspace.package\]/,/^\[/s/^version *= *"\(.*\)"/\1/p' Cargo.toml)" ]
# shellcheck disable=SC2046
cc_c examples/c/golden_tiles.c -o "$bin/golden_tiles-pc" $(pkg-config --cflags --libs td_transfer)
LD_LIBRARY_PATH="$(pkg-config --variable=libdir td_transfer)" "$bin/golden_tiles-pc" tests/data
# The installed files (D10): the versioned library, its SONAME link and the linker's
# link; a host records the SONAME.
pc_libdir=$(pkg-config --variable=libdir td_transfer)
pc_version=$(pkg-config --modversion td_transfer)
[ -f "$pc_libdir/libtd_transfer.so.$pc_version" ]
[ ! -L "$pc_libdir/libtd_transfer.so.$pc_version" ]
[ "$(readlink "$pc_libdir/libtd_transfer.so.$so_major")" = "libtd_transfer.so.$pc_version" ]
[ "$(readlink "$pc_libdir/libtd_transfer.so")" = "libtd_transfer.so.$so_major" ]
readelf -d "$bin/golden_tiles-pc" | grep -q "(NEEDED).*\[libtd_transfer.so.$so_major\]"
# shellcheck disable=SC2046
cc_cpp examples/cpp/mc_demo.cpp -o "$bin/mc_demo-pc-static" $(pkg-config --cflags td_transfer) \
  "$(pkg-config --variable=libdir td_transfer)/libtd_transfer.a" $(pkg-config --libs-only-l --static td_transfer | sed 's/-ltd_transfer//')
"$bin/mc_demo-pc-static" 5 2 3 >/dev/null
# A fully static host from `pkg-config --static --libs` (issue 17, D9): no library it
# names may lack a static archive (libgcc_s has none).
static_libs=$(pkg-config --static --libs td_transfer)
if grep -q -- '-lgcc_s' <<<"$static_libs"; then
  echo "pkg-config --static --libs td_transfer names -lgcc_s: $static_libs" >&2
  exit 1
fi
if printf 'int main(void) { return 0; }\n' | gcc -static -x c - -o "$work/static-probe" 2>/dev/null; then
  # shellcheck disable=SC2046,SC2086
  cc_c -static examples/c/golden_tiles.c -o "$bin/golden_tiles-pc-fully-static" \
    $(pkg-config --cflags td_transfer) $static_libs 2>"$work/static-link.log" ||
    { cat "$work/static-link.log" >&2; exit 1; }
  if readelf -d "$bin/golden_tiles-pc-fully-static" | grep -q '(NEEDED)'; then
    echo "golden_tiles-pc-fully-static needs shared libraries" >&2
    exit 1
  fi
  "$bin/golden_tiles-pc-fully-static" tests/data
else
  skip "cc -static with pkg-config --static --libs (no static C library here)"
fi

step "sanitizers and valgrind (.ci/sanitizers.sh)"
bash .ci/sanitizers.sh

step "the keepaway framework's drop-in agents (.ci/framework.sh)"
bash .ci/framework.sh

if [ ${#skipped[@]} -gt 0 ]; then
  printf '\nffi.sh passed, but SKIPPED:\n'
  printf '  - %s\n' "${skipped[@]}"
else
  printf '\nffi.sh passed.\n'
fi
