//! The Keepaway wing: keeper learners on the core's stand-alone simulator
//! ([`td_transfer::keepaway`]) and the paper's transfer experiments (§5.2, Tables 3–6).
//!
//! Data flows one way through the modules:
//!
//! | module | holds |
//! |---|---|
//! | [`run`] | heap-backed keeper agents, fixed-policy measurements, learning and transfer runs |
//! | [`calibration`] | one policy on one task against the public references: the calibration record (JSON) and its learning-curve crossings |
//! | [`experiment`] | the tables' conditions, source training, target runs, trials and seeds |
//! | [`records`] | the record file of sources and target runs, read back and merged across shards |
//! | [`analysis`] | numbers only: time-to-threshold, both threshold settings, paired t-tests, claims as data |
//! | [`usage`] | which mappings Value-Addition chooses: reruns of the MM conditions and their summary |
//! | [`render`] | the report, CSV, JSON and SVG files of an [`analysis::Analysis`] and of the usage summaries |

pub mod analysis;
pub mod calibration;
pub mod experiment;
pub mod records;
pub mod render;
pub mod run;
pub mod usage;

/// Simulated cycles (of 100 ms) in one hour.
pub(crate) const CYCLES_PER_HOUR: u64 = 36_000;

/// Whether `p` is the first perception model, whose record and output files leave the
/// choice unsaid (so that they read, and fingerprint, as before it existed).
pub(crate) fn is_full(p: &td_transfer::keepaway::Perception) -> bool {
    *p == td_transfer::keepaway::Perception::Full
}
