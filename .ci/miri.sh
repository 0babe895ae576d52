#!/usr/bin/env bash
# Miri (undefined behaviour, out-of-bounds and use-after-free checks, leak check at exit)
# over the core crate's tests and the ffi crate's tests: run from a clean clone as
# `bash .ci/miri.sh`.
#
# Needs the nightly toolchain with the miri and rust-src components; they are added if
# missing, and when that fails the script prints SKIPPED and exits 0.
#
# Miri interprets unoptimised MIR, thousands of times slower than the optimised tests, so
# the tests whose native run is long are skipped by name (MIRI_SKIP below, each pattern a
# substring as for `cargo test -- --skip`); everything else runs, on 2 cores within
# about 10 minutes. The ffi tests write and read snapshot files and the header, so
# isolation is off for them (-Zmiri-disable-isolation).
#
# Environment: MIRI_FULL=1 runs every test (hours).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "nightly toolchain with miri and rust-src"
if ! rustup +nightly component list --installed 2>/dev/null | grep -q '^miri' ||
  ! rustup +nightly component list --installed 2>/dev/null | grep -q '^rust-src'; then
  if ! rustup component add miri rust-src --toolchain nightly; then
    printf '\n!!! SKIPPED: Miri: rustup could not add miri and rust-src to the nightly toolchain\n'
    exit 0
  fi
fi
if ! cargo +nightly miri --version; then
  printf '\n!!! SKIPPED: Miri: cargo +nightly miri does not run\n'
  exit 0
fi
cargo +nightly miri setup

# Tests skipped under Miri, with their native cost: loops over 10^4..10^6 cases, whole
# learning or simulation runs, and statistical tests over thousands of draws. Their logic
# is exercised at small sizes by the tests that do run (the same functions with the same
# unsafe-free code paths), and natively by `cargo test`.
core_skip=(
  # tiles/fast.rs: 3·10^5 divisions, 65 535 ceilings, ~10^6 floor steps, 3000 tilings
  float_estimate_gives_the_euclidean_quotient
  float_ceiling_is_exact
  multiply_shift_is_floor_division_within_the_bound
  floor_step_is_floor_division
  fast_path_gives_the_reference_indices
  # snapshot.rs: every flipped bit of a snapshot, 10^4 random byte strings
  every_flipped_bit_is_detected
  arbitrary_bytes_never_panic
  # rng.rs, policy.rs: statistical tests over 10^5 draws
  uniform_below_stays_in_range_and_hits_every_value
  uniform_f64_is_in_unit_interval
  greedy_breaks_ties_uniformly
  full_exploration_is_uniform
  # keepaway: interception scans and pass tables over many layouts
  intercept_counts_turns_and_dashes
  pass_speeds_match_the_framework
)
ffi_skip=(
  # whole learning runs through the C functions, compared with the Rust runs
  keepaway_3v2_then_value_addition_on_4v3_through_c_is_the_core_run_bit_for_bit
  mc2d_through_c_is_the_rust_run_bit_for_bit
  value_addition_on_mc3d_through_c_is_the_rust_run_bit_for_bit
)

skip_args() {
  [ "${MIRI_FULL:-0}" = 1 ] && return 0
  local p
  for p in "$@"; do printf -- '--skip\n%s\n' "$p"; done
}

step "Miri: the core crate's tests (td-transfer)"
mapfile -t args < <(skip_args "${core_skip[@]}")
time cargo +nightly miri test -p td-transfer -- "${args[@]}"

step "Miri: the ffi crate's tests (td-transfer-ffi)"
mapfile -t args < <(skip_args "${ffi_skip[@]}")
time MIRIFLAGS="${MIRIFLAGS:-} -Zmiri-disable-isolation" \
  cargo +nightly miri test -p td-transfer-ffi -- "${args[@]}"

printf '\nmiri.sh passed.\n'
