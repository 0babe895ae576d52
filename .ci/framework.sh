#!/usr/bin/env bash
# CI for the UT keepaway framework's drop-in agents (examples/keepaway-framework): run from
# a clean clone as `bash .ci/framework.sh` (.ci/ffi.sh runs it at its end).
#
# 1. The agent library (tdt_keepaway_agent.cc + glue_simulator.cc, an `ext=` library with
#    `createAgent`) and the host framework_sim.cpp, which plays the framework's calls
#    (dlopen + createAgent, startEpisode / step with rewards in cycles / endEpisode on every
#    keeper, setParams, save at shutDown, load at construction) through the project's
#    keepaway simulator, are compiled with -Wall -Wextra -Werror -Wpedantic against the
#    stand-in SMDPAgent.h; glue_framework.cc's syntax is not checked (it needs the
#    framework's own headers).
# 2. The host runs 3v2 learning, the saved keepers loaded and greedy, 4v3 with
#    Value-Addition from a saved 3v2 keeper and 4v3 without transfer, prints the learning
#    curves and fails unless 3v2 learned; natively, then (shorter) with the host and the
#    agent library under AddressSanitizer + UBSan (leaks on) and under valgrind memcheck
#    (any error or leak fails).
#
# Environment: FRAMEWORK_EPISODES="3V2 4V3 BLOCK" (default "4000 3000 500") for the native
# run; FRAMEWORK_SAN_EPISODES (default "1000 500 250") under the sanitizers;
# FRAMEWORK_VALGRIND_EPISODES (default "300 100 100") under valgrind.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }
read -r -a native <<<"${FRAMEWORK_EPISODES:-4000 3000 500}"
read -r -a sanitized <<<"${FRAMEWORK_SAN_EPISODES:-1000 500 250}"
read -r -a grinded <<<"${FRAMEWORK_VALGRIND_EPISODES:-300 100 100}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

step "build the ffi crate (release)"
cargo build -p td-transfer-ffi --release
lib=$(cd "${CARGO_TARGET_DIR:-target}/release" && pwd)
so_major=$(sed -n '/^\[workspace.package\]/,/^\[/s/^version *= *"\([0-9]*\)\..*"/\1/p' Cargo.toml)
ln -sfn libtd_transfer.so "$lib/libtd_transfer.so.$so_major"

src=examples/keepaway-framework
cxx=(g++ -std=c++17 -Wall -Wextra -Werror -Wpedantic -I"$src/standin" -I"$src" -Iinclude)
# Builds the agent library and the host with the extra flags "$@" into $work/$name.
build() {
  local name=$1
  shift
  mkdir -p "$work/$name"
  # -fno-gnu-unique: a library with GNU unique symbols (C++ inline statics) is never
  # unloaded by dlclose, and valgrind would report the loader's blocks as reachable.
  "${cxx[@]}" "$@" -fPIC -shared -fno-gnu-unique "$src/tdt_keepaway_agent.cc" "$src/glue_simulator.cc" \
    -L"$lib" -ltd_transfer -o "$work/$name/libtdt_keepaway_agent.so"
  "${cxx[@]}" "$@" "$src/framework_sim.cpp" -L"$lib" -ltd_transfer -ldl \
    -o "$work/$name/framework_sim"
}

step "compile (plain, and with AddressSanitizer + UBSan)"
build plain -O2 -g
build asan -O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all

export LD_LIBRARY_PATH="$lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
step "the framework's call sequence: ${native[*]} (3v2, 4v3 episodes, block)"
mkdir -p "$work/run-plain"
"$work/plain/framework_sim" "$work/plain/libtdt_keepaway_agent.so" "$work/run-plain" "${native[@]}"

step "under AddressSanitizer + UBSan: ${sanitized[*]}"
mkdir -p "$work/run-asan"
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  "$work/asan/framework_sim" "$work/asan/libtdt_keepaway_agent.so" "$work/run-asan" "${sanitized[@]}"

if command -v valgrind >/dev/null; then
  step "under valgrind: ${grinded[*]}"
  mkdir -p "$work/run-valgrind"
  valgrind -q --error-exitcode=1 --leak-check=full --show-leak-kinds=all --errors-for-leak-kinds=all \
    --suppressions=.ci/valgrind.supp \
    "$work/plain/framework_sim" "$work/plain/libtdt_keepaway_agent.so" "$work/run-valgrind" "${grinded[@]}"
else
  echo "valgrind is not installed (.ci/sanitizers.sh installs it when it can)" >&2
  exit 1
fi
printf '\nframework.sh passed.\n'
