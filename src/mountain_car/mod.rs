//! The Mountain Car wing: learning runs on MC2D and MC3D and the paper's 2D → 3D
//! transfer experiment (§5.1, Fig. 2, Table 2).
//!
//! Data flows one way through the modules:
//!
//! | module | holds |
//! |---|---|
//! | [`run`] | heap-backed Sarsa(λ) agents, [`run::LearningRun`] settings, [`run::learn`], [`run::run_episode`] |
//! | [`experiment`] | the experiment's settings, agents, seeds and trials ([`experiment::run_trial`] → [`experiment::TrialResult`]) |
//! | [`records`] | the record file trials are saved in, read back from and merged across shards |
//! | [`analysis`] | numbers only: time to threshold, scores, Welch tests, Table 2, verdicts as data |
//! | [`render`] | the text report, JSON, CSV and SVG files, made from an [`analysis::Analysis`] |

pub mod analysis;
pub mod experiment;
pub mod records;
pub mod render;
pub mod run;
pub mod sensitivity;
