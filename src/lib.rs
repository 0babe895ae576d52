//! # td-transfer-lab
//!
//! The std side of td-transfer: heap-backed agents, the Mountain Car learning runs that
//! the examples and tests share, small statistics, and a parallel trial runner.
//! Everything that decides a number lives in the `no_std` core ([`td_transfer`]); this
//! crate only allocates storage, loops over episodes and summarises.

pub mod mountain_car;
pub mod plot;
pub mod report;
pub mod stats;
pub mod trials;
pub mod welch;
