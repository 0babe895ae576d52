//! # td-transfer
//!
//! The `no_std`, allocation-free core of td-transfer, a reference implementation of
//! **Value-Addition** transfer for temporal-difference learners (Fachantidis, Partalas,
//! Taylor & Vlahavas, "An autonomous transfer learning algorithm for TD-learners",
//! SETN 2014).
//!
//! | module | holds |
//! |---|---|
//! | [`tiles`] | tiles3-compatible tile coding, the fixed tile hash, tiles3's IHT, collision tables |
//! | [`qfunction`] | linear action values over tiles and their shape ([`qfunction::QMeta`]) |
//! | [`traces`] | replacing eligibility traces, updated lazily (the default) or eagerly (the reference) |
//! | [`episode`] | the one episode stepper: environments, features, offsets, the decision order |
//! | [`policy`] | ε-greedy selection with random tie-breaking |
//! | [`sarsa`] | Sarsa(λ) for MDPs and SMDPs over either kind of traces |
//! | [`mountain_car`] | Mountain Car 2D and 3D |
//! | [`keepaway`] | Keepaway soccer: server physics, referee, skills, SMDP driver, mappings |
//! | [`snapshot`] | frozen Q-functions as versioned bytes |
//! | [`mapping`] | inter-task mappings ⟨X^S, X^A⟩ |
//! | [`transfer`] | frozen source Q, Q-value reuse, Value-Addition, mapping usage |
//! | [`term_table`] | a per-variable frozen source with its terms tabulated (the same values, read from a table) |
//! | [`value_table`] | a joint frozen source with its values tabulated over its task's box (the same values, read from a table) |
//! | [`rng`] | the specified PRNG (xoshiro256++ seeded by SplitMix64) |
//! | [`error`] | the crate's one error type |
//!
//! The crate never allocates and never panics on bad input: tables and traces live in
//! storage the caller provides, and every fallible call returns [`Error`]. All
//! transcendental maths goes through `libm`, so a seed gives the same run bit for bit on
//! every target.
#![no_std]
#![forbid(unsafe_code)]

pub mod episode;
pub mod error;
pub mod keepaway;
pub mod mapping;
pub mod mountain_car;
pub mod policy;
pub mod qfunction;
pub mod reading;
pub mod recognition;
pub mod rng;
pub mod sarsa;
pub mod snapshot;
mod term_cache;
mod term_plan;
pub mod term_table;
pub mod tiles;
pub mod traces;
pub mod transfer;
pub mod value_table;

pub use error::Error;
pub use rng::Xoshiro256PlusPlus;
pub use sarsa::{Observation, SarsaConfig, SarsaLambda};
