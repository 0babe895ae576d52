//! The one error type of the crate.

use core::fmt;

/// Everything that can go wrong in the core.
///
/// Every fallible function returns this type; nothing in the crate panics on bad input.
/// Variants carry `&'static str` names rather than owned strings so the type stays
/// `Copy` and allocation-free.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// A floating-point input was NaN or infinite.
    NonFinite {
        /// Which input (for example `"state"`, `"reward"`).
        what: &'static str,
    },
    /// A float scaled by the number of tilings does not fit the exactly representable
    /// integer range (|x · tilings| must stay below 2^53).
    CoordinateOutOfRange,
    /// A slice had the wrong length.
    LengthMismatch {
        /// Which slice.
        what: &'static str,
        /// The length that was required.
        expected: usize,
        /// The length that was given.
        actual: usize,
    },
    /// An action index was outside `0..actions`.
    UnknownAction {
        /// The action given.
        action: usize,
        /// The number of actions of the task.
        actions: usize,
    },
    /// A configuration value was outside its documented range.
    InvalidParameter {
        /// The parameter's name as documented.
        name: &'static str,
        /// The documented range or rule it broke.
        expected: &'static str,
    },
    /// A fixed-capacity table (index hash table or safe collision table) has no free slot.
    TableFull,
    /// A method was called in the wrong phase of an episode, for example `step` before
    /// `start_episode`.
    EpisodeState {
        /// What the call needed.
        expected: &'static str,
    },
    /// A TD update would take a weight beyond the range in which every action value stays
    /// finite (`|w| ≤ f64::MAX / (2 · tiles per action)`), for example after rewards near
    /// `f64::MAX`. The learner refused it and is as it was before the call.
    WeightOverflow,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NonFinite { what } => write!(f, "{what} contains NaN or an infinity"),
            Error::CoordinateOutOfRange => f.write_str(
                "a scaled tile-coding input is too large (|x * tilings| must be < 2^53)",
            ),
            Error::LengthMismatch {
                what,
                expected,
                actual,
            } => write!(f, "{what} has length {actual}, expected {expected}"),
            Error::UnknownAction { action, actions } => {
                write!(
                    f,
                    "action {action} is out of range (the task has {actions} actions)"
                )
            }
            Error::InvalidParameter { name, expected } => {
                write!(f, "parameter `{name}` is invalid: expected {expected}")
            }
            Error::TableFull => f.write_str("the fixed-capacity table is full"),
            Error::EpisodeState { expected } => write!(f, "wrong episode phase: {expected}"),
            Error::WeightOverflow => f.write_str(
                "the update would take a weight out of the finite range (reward or values too large); nothing changed",
            ),
        }
    }
}

impl core::error::Error for Error {}

/// Checks that every value of `values` is finite.
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<(), Error> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite { what })
    }
}

/// Checks that `actual == expected`.
pub(crate) fn check_len(what: &'static str, expected: usize, actual: usize) -> Result<(), Error> {
    if expected == actual {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            what,
            expected,
            actual,
        })
    }
}
