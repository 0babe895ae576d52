#!/usr/bin/env bash
# Fuzzing in CI: replays the committed corpus of every cargo-fuzz target (fuzz/corpus/<t>,
# which holds every crashing input found so far) and fuzzes each target for a short while.
# A crash fails the run. Needs the nightly toolchain and cargo-fuzz; without them it
# prints SKIPPED and exits 0. The long runs are recorded in docs/hardening.md.
#
#   bash .ci/fuzz.sh            # about 20 s of fuzzing per target
#   FUZZ_SECONDS=600 bash .ci/fuzz.sh
set -euo pipefail
cd "$(dirname "$0")/.."

CARGO_FUZZ_VERSION=0.13.1
seconds=${FUZZ_SECONDS:-20}
targets=(snapshot ffi tiles mapping keepaway_state)

skip() {
  printf '\n!!! SKIPPED: fuzzing (%s)\n' "$*"
  exit 0
}

if ! cargo +nightly --version >/dev/null 2>&1; then
  skip "the nightly toolchain is not installed (rustup toolchain install nightly)"
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "installing cargo-fuzz $CARGO_FUZZ_VERSION"
  if ! cargo install cargo-fuzz --version "$CARGO_FUZZ_VERSION" --locked; then
    skip "cargo install cargo-fuzz --version $CARGO_FUZZ_VERSION failed"
  fi
fi
cargo fuzz --version

start=$SECONDS
echo "==> fuzz crate: format and clippy"
cargo fmt --manifest-path fuzz/Cargo.toml -- --check
cargo +nightly clippy --manifest-path fuzz/Cargo.toml -p td-transfer-fuzz --all-targets -- -D warnings

echo "==> build every target (AddressSanitizer, debug assertions)"
cargo +nightly fuzz build

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# Same limits as the recorded runs: a unit slower than 10 s is a hang.
limits=(-rss_limit_mb=4096 -timeout=10 -print_final_stats=1)
for t in "${targets[@]}"; do
  echo "==> $t: replay fuzz/corpus/$t"
  # `-runs=0` runs every corpus input once and fuzzes nothing; it fails on a crash.
  if ! cargo +nightly fuzz run "$t" "fuzz/corpus/$t" -- -runs=0 "${limits[@]}" \
      >"$work/$t-replay.log" 2>&1; then
    tail -n 60 "$work/$t-replay.log"
    echo "!!! $t: a committed corpus input fails"
    exit 1
  fi
  grep -E '^stat::number_of_executed_units' "$work/$t-replay.log" || true

  echo "==> $t: fuzz for ${seconds} s"
  mkdir -p "$work/$t"
  # New inputs go to the scratch directory; the committed corpus is only read.
  if ! cargo +nightly fuzz run "$t" "$work/$t" "fuzz/corpus/$t" -- \
      -max_total_time="$seconds" "${limits[@]}" >"$work/$t.log" 2>&1; then
    tail -n 60 "$work/$t.log"
    echo "!!! $t: the fuzzer found a crash; the input is in fuzz/artifacts/$t/"
    exit 1
  fi
  grep -E '^stat::number_of_executed_units' "$work/$t.log" || true
done
printf '\nfuzz: %d targets replayed and fuzzed in %d s\n' "${#targets[@]}" $((SECONDS - start))
