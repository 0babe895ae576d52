//! Regression tests for the crashes the fuzz targets found (`fuzz/`, docs/hardening.md).
//! Each test names its target and the crashing input's bytes; the inputs are also in the
//! committed corpus, so `.ci/fuzz.sh` replays them.

use td_transfer::keepaway::KeepawayConfig;
use td_transfer::keepaway::state::{MAX_STATE, is_angle, state_len};

/// Fuzz target `keepaway_state`, input `[0x21]`: `state_len(0, 0)` computed `0 + 0 − 3`
/// and panicked with an overflow (and `is_angle` with it), although both are public and
/// documented to take any counts.
#[test]
fn state_len_and_is_angle_take_any_counts() {
    assert_eq!(state_len(0, 0), 0);
    assert_eq!(state_len(1, 0), 1);
    assert_eq!(state_len(0, 1), 0);
    assert_eq!(state_len(usize::MAX, usize::MAX), usize::MAX - 3);
    assert!(!is_angle(0, 0, 0));
    assert!(!is_angle(0, 1, 0));
    // One keeper: 1 variable, and no teammate angles.
    assert!(!is_angle(1, 0, 0));
    let _ = is_angle(usize::MAX, usize::MAX, usize::MAX - 4);
    // An unvalidated configuration reports a length instead of panicking.
    assert_eq!(KeepawayConfig::new(0, 0).state_len(), 0);
}

/// The fix changes nothing for real tasks: 3v2 has 13 variables, the last two angles.
#[test]
fn state_len_and_is_angle_are_unchanged_for_valid_counts() {
    assert_eq!(state_len(3, 2), 13);
    assert_eq!(state_len(4, 3), 19);
    assert_eq!(MAX_STATE, 31);
    let angles: Vec<usize> = (0..13).filter(|&i| is_angle(3, 2, i)).collect();
    assert_eq!(angles, [11, 12]);
    let angles: Vec<usize> = (0..31).filter(|&i| is_angle(6, 5, i)).collect();
    assert_eq!(angles, [26, 27, 28, 29, 30]);
}
