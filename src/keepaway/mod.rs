//! The Keepaway wing.

pub mod experiment;
pub mod run;
pub mod usage;
