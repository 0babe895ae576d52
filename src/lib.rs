//! # td-transfer-lab
//!
//! The std side of td-transfer: heap-backed agents, the Mountain Car and Keepaway learning
//! and transfer experiments that the examples and tests share, statistics, plots, record
//! files and a parallel trial runner. Everything that decides a number lives in the
//! `no_std` core ([`td_transfer`]); this crate only allocates storage, loops over
//! episodes and summarises.
//!
//! Each domain is a wing of the same shape, data flowing one way:
//! `run` → `experiment` → `records` → `analysis` → `render`. The analysis only computes
//! (its results are data: numbers, p-values, verdict outcomes) and the rendering only
//! formats what the analysis computed.
//!
//! | module | holds |
//! |---|---|
//! | [`mountain_car`] | Mountain Car 2D/3D learning runs and the 2D → 3D transfer experiment (§5.1) |
//! | [`keepaway`] | Keepaway learning runs, the transfer experiments of Tables 3–6 (§5.2) and which mappings Value-Addition chooses |
//! | [`trials`] | trial seeds, thread count, the parallel trial runner (rayon) and shards |
//! | [`stats`] | means, standard deviations and standard errors over trials; Welch's and the paired t-test (Student t from `statrs`) |
//! | [`formats`] | JSON Lines record files, `results.json` printing and CSV tables (serde, csv) |
//! | [`progress`] | progress bars on stderr (indicatif) |
//! | [`plot`] | line plots as SVG |
//! | [`snapshot_file`] | Q-table snapshot files and atomic writes |

pub mod formats;
pub mod keepaway;
pub mod mountain_car;
pub mod plot;
pub mod progress;
pub mod reading;
pub mod snapshot_file;
pub mod stats;
pub mod trials;
