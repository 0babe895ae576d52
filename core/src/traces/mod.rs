//! Replacing eligibility traces, and the two ways [`crate::SarsaLambda`] applies its TD
//! updates through them.
//!
//! | strategy | traces | cost of a step | the weights |
//! |---|---|---|---|
//! | [`Lazy`] (the default) | [`LazyTraces`] | O(active tiles + trace lifetime) | a traced weight's update is pending until the weight is read or its trace ends |
//! | [`Eager`] (the reference) | [`ReplacingTraces`] | O(live traces) | every traced weight is updated at every step |
//!
//! Both keep the same traces bit for bit: a trace is set to 1 when its tile is active for
//! the chosen action, cleared when it is active for another action, multiplied by the
//! step's decay `γ^τ λ` after every update and dropped below the minimum trace. Their
//! action values differ only by the order of floating-point additions
//! (`tests/lazy_equivalence.rs` bounds the difference and compares learning curves).
//! They differ in what they do when their storage is too small: the eager list evicts its
//! smallest trace and counts it ([`Traces::evictions`]); the lazy traces refuse a `CAP`
//! that could ever need an eviction, and a decay so close to 1 that a trace would outlive
//! [`MAX_TRACE_LIFETIME`] updates.

mod lazy;
mod replacing;

pub use lazy::{LazyTraces, MAX_TRACE_LIFETIME, trace_lifetime};
pub use replacing::ReplacingTraces;

use crate::error::Error;

/// Marks a weight without a live trace in a position map (the map's entries are list or
/// ring slots, so a table must have fewer than `u32::MAX` weights).
const ABSENT: u32 = u32::MAX;

/// What can be read from a learner's traces ([`crate::SarsaLambda::traces`]).
///
/// Implemented by [`ReplacingTraces`] and [`LazyTraces`] only; the updates the learner
/// makes through them are crate-internal, so that no caller can break their invariants.
/// Their `Debug` output is a summary (a position map has one entry per weight).
pub trait Traces: sealed::Update + core::fmt::Debug {
    /// The trace of weight `index`, in `[min_trace, 1]`, or 0 when it has none or `index`
    /// is outside the table.
    fn get(&self, index: u32) -> f64;

    /// The number of weights with a live trace.
    fn live(&self) -> usize;

    /// How many times a full trace list evicted its smallest trace (always 0 for
    /// [`LazyTraces`], whose capacity is checked to suffice).
    fn evictions(&self) -> u64;
}

/// What traces need of a learner's settings ([`crate::SarsaConfig`]), so that this module
/// does not depend on the learner's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceSettings {
    /// The decay per decision of an MDP step, γλ.
    pub decay: f64,
    /// Traces below this are dropped, in `(0, 1]`.
    pub min_trace: f64,
    /// Active tiles per action (traces set per decision).
    pub tiles_per_action: usize,
}

/// How a [`crate::SarsaLambda`] keeps its traces: [`Lazy`] or [`Eager`].
pub trait TraceStrategy {
    /// The traces over a position map `P` (one `u32` per weight) with `CAP` inline entries.
    type Traces<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize>: Traces;

    /// Empty traces for a learner with `settings` (already validated) over
    /// `positions.len()` weights; `positions` is overwritten.
    ///
    /// # Errors
    /// The errors of [`ReplacingTraces::new`] or [`LazyTraces::new`].
    fn traces<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize>(
        settings: TraceSettings,
        positions: P,
    ) -> Result<Self::Traces<P, CAP>, Error>;
}

/// Lazy updates ([`LazyTraces`]): the default strategy, exact up to rounding, at
/// O(active tiles + trace lifetime) per step. `CAP` must hold `tiles_per_action · L`
/// entries, `L` = [`trace_lifetime`]`(γλ, min_trace)` ≤ [`MAX_TRACE_LIFETIME`] (90 for
/// λ = 0.95, γ = 1 and a minimum trace of 0.01; 1 for λ = 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Lazy;

/// Eager updates ([`ReplacingTraces`]): the reference, at O(live traces) per step, for any
/// λ and γ and any `CAP ≥ 1` (a full list evicts its smallest trace).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Eager;

impl TraceStrategy for Lazy {
    type Traces<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize> = LazyTraces<P, CAP>;

    fn traces<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize>(
        settings: TraceSettings,
        positions: P,
    ) -> Result<LazyTraces<P, CAP>, Error> {
        LazyTraces::new(
            settings.decay,
            settings.min_trace,
            settings.tiles_per_action,
            positions,
        )
    }
}

impl TraceStrategy for Eager {
    type Traces<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize> = ReplacingTraces<P, CAP>;

    fn traces<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize>(
        settings: TraceSettings,
        positions: P,
    ) -> Result<ReplacingTraces<P, CAP>, Error> {
        ReplacingTraces::new(settings.min_trace, positions)
    }
}

pub(crate) mod sealed {
    /// The learner's side of [`super::Traces`]. Every `index` is below the table size and
    /// `weights` is the learner's table: the learner validates features before it calls.
    pub trait Update {
        /// Weight `index` with its pending update.
        fn read(&self, weights: &[f64], index: u32) -> f64;

        /// Fails unless an update with trace decay `decay` can be applied exactly (checked
        /// before the learner changes anything).
        fn check_decay(&self, decay: f64) -> Result<(), crate::Error>;

        /// Adds `step · e_i` to every weight `i` with a live trace `e_i`, then multiplies
        /// every trace by `decay` and drops those that fall below the minimum: the update
        /// of one TD error fused with the decay that precedes the next decision.
        fn update_then_decay(&mut self, weights: &mut [f64], step: f64, decay: f64);

        /// Drops the trace of `index`, if any.
        fn clear(&mut self, weights: &mut [f64], index: u32);

        /// Sets the trace of `index` to 1 (replacing, not accumulating).
        fn set(&mut self, weights: &mut [f64], index: u32);

        /// A decision's trace changes: clears the traces of every action's tiles but
        /// `action`'s, in feature order, then sets `action`'s (`features` holds `n` tiles
        /// per action, action-major).
        fn commit(&mut self, weights: &mut [f64], features: &[u32], n: usize, action: usize) {
            for (b, tiles) in features.chunks_exact(n).enumerate() {
                if b != action {
                    for &t in tiles {
                        self.clear(weights, t);
                    }
                }
            }
            for &t in &features[action * n..(action + 1) * n] {
                self.set(weights, t);
            }
        }

        /// Applies every pending update and drops every trace.
        fn clear_all(&mut self, weights: &mut [f64]);

        /// Adds every pending update to `weights` (a copy of the learner's table) and
        /// keeps the traces as they are.
        fn add_pending(&self, weights: &mut [f64]);
    }
}
