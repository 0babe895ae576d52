//! # td-transfer-lab
//!
//! The std side of td-transfer: heap-backed agents, the Mountain Car learning and
//! transfer experiments that the examples and tests share, statistics, plots, record
//! files and a parallel trial runner. Everything that decides a number lives in the
//! `no_std` core ([`td_transfer`]); this crate only allocates storage, loops over
//! episodes and summarises.

pub mod keepaway;
pub mod keepaway_experiment;
pub mod keepaway_usage;
pub mod mc_report;
pub mod mc_transfer;
pub mod mountain_car;
pub mod plot;
pub mod report;
pub mod snapshot_file;
pub mod stats;
pub mod trials;
