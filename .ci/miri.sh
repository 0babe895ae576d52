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
# isolation is off (-Zmiri-disable-isolation).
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

# Tests skipped under Miri, with their cost: loops over 10^4..10^6 cases (native
# milliseconds, Miri minutes), and whole learning runs through the C functions. Their code
# paths are exercised at small sizes by the tests that do run, and every one of them runs
# natively in `cargo test`. Measured under Miri (virtual clock, 2 busy cores): the core's
# remaining tests take about 1 minute of interpretation in all.
skip=(
  # core, tiles/coords.rs and tiles/fast.rs: 10^5..10^6 quantisations, divisions, floor
  # steps and ceilings, 3000 random tilings, 2000 random per-variable action tilings
  variable_action_tiles_are_the_per_variable_reference
  quantize_is_libm_floor
  float_estimate_gives_the_euclidean_quotient
  float_ceiling_is_exact
  multiply_shift_is_floor_division_within_the_bound
  floor_step_is_floor_division
  fast_path_gives_the_reference_indices
  # core, snapshot.rs: 32 round trips of 2 KiB tables, every flipped bit of a snapshot,
  # random byte strings (35, 22 and 19 s of Miri's clock, two thirds of the core's total);
  # the patterns also skip the version-2 tests of the same names (version_two_…)
  round_trip_of_every_input_count_and_a_larger_table
  every_flipped_bit_is_detected
  arbitrary_bytes_never_panic
  # core, policy.rs: 10^4 tie-breaking draws
  greedy_breaks_ties_uniformly
  # core, keepaway/skills.rs: the simulation's exact shortcuts against the original code
  # over 2000..20000 random scenes each (natively under a second; Miri: tens of minutes)
  reach_bounds_agree_with_the_count
  interception_on_a_path_is_the_direct_scan
  fastest_to_ball_is_the_least_scan
  get_open_matches_the_per_point_reference
  # core, keepaway/mod.rs: 3 x 4000 cycles of server perception, every player's decision
  # taken twice per cycle on cloned simulators (natively 13 s unoptimised, four times the
  # longest scan above; under Miri a version cut to 40 cycles per task was still running
  # after 4 minutes). Miri runs the world model's sense, see, settle and hear through
  # after_a_see_every_world_model_has_the_ball_within_the_quantisation instead (40 cycles
  # of 3v2 under Miri, 83 s of its clock with both cores busy)
  server_players_decide_from_their_world_models_only
  # ffi: spawns `mkfifo` (Miri runs no processes and does not emulate open flags)
  a_fifo_is_refused_without_blocking
  # ffi: whole learning runs through the C functions, compared with the Rust runs
  keepaway_3v2_then_value_addition_on_4v3_through_c_is_the_core_run_bit_for_bit
  server_perception_through_c_is_the_core_run_bit_for_bit
  mc2d_through_c_is_the_rust_run_bit_for_bit
  value_addition_on_mc3d_through_c_is_the_rust_run_bit_for_bit
  a_non_default_reading_through_c_is_the_rust_run_bit_for_bit
  # ffi: two MC2D episodes from scratch recording visits (thousands of steps)
  visits_and_observation_box_setters_check_their_input
)
args=()
if [ "${MIRI_FULL:-0}" != 1 ]; then
  for p in "${skip[@]}"; do args+=(--skip "$p"); done
fi

# One invocation for both crates, so that libm's `force-soft-floats` feature (selected
# through the core, the only crate that depends on libm directly) reaches the ffi crate's
# build too: Miri cannot run libm's x86 `sqrtsd` inline assembly. The soft sqrt is
# correctly rounded like the instruction, so the results are the same.
step "Miri: the core crate's tests (td-transfer) and the ffi crate's tests (td-transfer-ffi)"
time MIRIFLAGS="${MIRIFLAGS:-} -Zmiri-disable-isolation" \
  cargo +nightly miri test -p td-transfer -p td-transfer-ffi --features libm/force-soft-floats \
  -- "${args[@]}"

printf '\nmiri.sh passed.\n'
