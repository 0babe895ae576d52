//! Lazy replacing traces: the Sarsa(λ) update of [`super::ReplacingTraces`] at a cost of
//! O(active tiles + trace lifetime) per step instead of O(live traces) (the default
//! strategy, [`super::Lazy`]).
//!
//! # The idea
//! All traces set at the same step `s` have the same value at every later update `u`:
//! `e_s(u) = d_(s+1)·…·d_(u−1)`, the product of the decays in between (`d = γ^τ λ`, constant
//! unless SMDP durations vary with γ < 1), multiplied in that order as the eager list does.
//! So the update `Σ_u step_u · e_s(u)` that the eager learner adds to each of their weights
//! one update at a time is the same for all of them: the lazy traces keep, per set step,
//! its current trace value and that pending sum, and per live trace only the step it was
//! set at. A weight's current value is `w_i + T_(s_i)`, computed in O(1) when it is read;
//! `T_(s_i)` is added to the weight when its trace is replaced or cleared, when it expires
//! and at the end of the episode.
//!
//! A trace expires after at most `L` updates, `L` = [`trace_lifetime`]`(γλ, min_trace)`:
//! every decay is at most `γλ`, and a rounded product does not grow when a factor shrinks.
//! So at most `L` set steps are live at a time; the per-step values sit in a ring of `L`
//! slots, and one update is one pass of `L` multiply-adds over it, with no random memory
//! access for the traces that are merely decaying. Traces set earlier are never larger,
//! so they expire first: live traces sit in a ring in the order they were set and the
//! expired ones are always at its head. A trace replaced or cleared early leaves a dead
//! entry behind, dropped when it reaches the head. The ring never holds more than `L · n`
//! entries (`n` tiles are set per step), so `CAP ≥ L · n` guarantees that no trace is ever
//! evicted, which is the regime in which the eager learner never evicts either and the two
//! compute the same function up to rounding.
//!
//! # Rounding
//! The traces are the eager learner's bit for bit (the same repeated multiplication) and
//! so is each term `step_u · e_s(u)`; only the order of the additions differs
//! (`w + (a_1 + a_2 + …)` instead of `((w + a_1) + a_2) + …`), so a weight differs from the
//! eager one by at most about `(L + 1)·ε·Σ_u |step_u|` per trace lifetime
//! (`tests/lazy_equivalence.rs` checks a bound of this form on 2·10^5 steps). The lazy
//! value depends only on the steps since the trace was set, never on an absolute clock, so
//! two weights with the same history stay exactly equal, as in the eager learner: exact
//! ties between actions, which ε-greedy breaks at random, survive.

use super::{ABSENT, Traces, sealed::Update};
use crate::error::Error;
use core::fmt;

/// The longest trace lifetime, in updates, that [`LazyTraces`] supports (with λ = 0.95,
/// γ = 1 and a minimum trace of 0.01 it is 90).
pub const MAX_TRACE_LIFETIME: usize = 512;

#[derive(Debug, Clone, Copy)]
struct Entry {
    /// The weight, or [`ABSENT`] for a dead entry.
    index: u32,
    /// The slot of the step it was set at in the per-step ring.
    step: u32,
}

const EMPTY: Entry = Entry {
    index: ABSENT,
    step: 0,
};

/// The number of updates a trace set to 1 takes part in before the eager learner drops
/// it: the first `j ≥ 1` with `1·d·d·…·d` (`j` factors, multiplied in that order) below
/// `min_trace`, or `None` if it exceeds [`MAX_TRACE_LIFETIME`].
pub fn trace_lifetime(decay: f64, min_trace: f64) -> Option<usize> {
    let mut trace = 1.0f64;
    for j in 1..=MAX_TRACE_LIFETIME {
        trace *= decay;
        if trace < min_trace {
            return Some(j);
        }
    }
    None
}

/// Replacing traces whose weight updates are applied lazily.
///
/// # Storage
/// `CAP` ring entries inline (8 bytes each), two tables of [`MAX_TRACE_LIFETIME`] floats
/// (8 KiB), and a caller-provided position map `P` of one `u32` per weight.
pub struct LazyTraces<P, const CAP: usize> {
    ring: [Entry; CAP],
    head: usize,
    len: usize,
    alive: usize,
    position: P,
    min_trace: f64,
    /// The largest decay per update, `γλ`, that fixes `lifetime`.
    max_decay: f64,
    /// `L`, the slots of the per-step ring.
    lifetime: usize,
    /// The slot of the current step: traces set now go there.
    cursor: usize,
    /// `trace[k]`: the trace of every weight set at the step of slot `k` (below
    /// `min_trace` once expired).
    trace: [f64; MAX_TRACE_LIFETIME],
    /// `sums[k]`: their pending update `T_s`.
    sums: [f64; MAX_TRACE_LIFETIME],
    /// No update since the oldest live trace was set, so every live pending sum is +0.0.
    fresh: bool,
}

impl<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize> LazyTraces<P, CAP> {
    /// Empty traces over `position.len()` weights whose decay per update is at most
    /// `max_decay` (`γλ`); `position` is overwritten. `tiles_per_step` is the most traces
    /// set per step.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `max_decay` is not in `[0, 1]`, `min_trace` not in
    /// `(0, 1]`, the lifetime ([`trace_lifetime`]) exceeds [`MAX_TRACE_LIFETIME`] (as it
    /// does for γλ = 1), `CAP` is below `lifetime · tiles_per_step`, or the map has
    /// `u32::MAX` entries or more.
    pub fn new(
        max_decay: f64,
        min_trace: f64,
        tiles_per_step: usize,
        mut position: P,
    ) -> Result<Self, Error> {
        let bad = |name, expected| Err(Error::InvalidParameter { name, expected });
        if !(0.0..=1.0).contains(&max_decay) {
            return bad("lambda · gamma", "0 <= lambda · gamma <= 1");
        }
        if !(min_trace > 0.0 && min_trace <= 1.0) {
            return bad("min_trace", "0 < min_trace <= 1");
        }
        let Some(lifetime) = trace_lifetime(max_decay, min_trace) else {
            return bad(
                "trace lifetime",
                "at most MAX_TRACE_LIFETIME updates for lazy traces (lambda · gamma < 1)",
            );
        };
        if lifetime.saturating_mul(tiles_per_step.max(1)) > CAP {
            return bad(
                "CAP",
                "at least tiles_per_action · trace lifetime for lazy traces",
            );
        }
        if position.as_ref().len() >= ABSENT as usize {
            return bad("trace storage", "fewer than u32::MAX weights");
        }
        position.as_mut().fill(ABSENT);
        Ok(Self {
            ring: [EMPTY; CAP],
            head: 0,
            len: 0,
            alive: 0,
            position,
            min_trace,
            max_decay,
            lifetime,
            cursor: 0,
            trace: [0.0; MAX_TRACE_LIFETIME],
            sums: [0.0; MAX_TRACE_LIFETIME],
            fresh: true,
        })
    }

    /// `L`: the most updates a trace takes part in.
    pub fn lifetime(&self) -> usize {
        self.lifetime
    }

    fn next(&self, slot: usize) -> usize {
        if slot + 1 == CAP { 0 } else { slot + 1 }
    }

    /// Applies the pending update of the live entry in `slot` and kills it.
    #[inline]
    fn retire(&mut self, weights: &mut [f64], slot: usize) {
        let e = self.ring[slot];
        weights[e.index as usize] += self.sums[e.step as usize];
        self.position.as_mut()[e.index as usize] = ABSENT;
        self.ring[slot].index = ABSENT;
        self.alive -= 1;
    }

    /// Appends a live entry for `index` (whose trace must be dead) in the current step's
    /// slot.
    #[inline]
    fn push(&mut self, weights: &mut [f64], index: u32) {
        if self.alive == 0 {
            self.fresh = true;
        }
        if self.len == CAP {
            // Unreachable when CAP ≥ lifetime · tiles per step (checked by `new`); kept so
            // that a misuse degrades to an early expiry rather than a panic.
            self.pop(weights);
        }
        let mut slot = self.head + self.len;
        if slot >= CAP {
            slot -= CAP;
        }
        self.ring[slot] = Entry {
            index,
            step: self.cursor as u32,
        };
        self.len += 1;
        self.alive += 1;
        self.position.as_mut()[index as usize] = slot as u32;
    }

    /// Drops the entry at the head, applying its update if it is live.
    #[inline]
    fn pop(&mut self, weights: &mut [f64]) {
        if self.ring[self.head].index != ABSENT {
            self.retire(weights, self.head);
        }
        self.head = self.next(self.head);
        self.len -= 1;
    }
}

impl<P, const CAP: usize> fmt::Debug for LazyTraces<P, CAP> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LazyTraces")
            .field("live", &self.alive)
            .field("capacity", &CAP)
            .field("min_trace", &self.min_trace)
            .field("max_decay", &self.max_decay)
            .field("lifetime", &self.lifetime)
            .finish_non_exhaustive()
    }
}

impl<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize> Traces for LazyTraces<P, CAP> {
    fn get(&self, index: u32) -> f64 {
        match self.position.as_ref().get(index as usize) {
            Some(&slot) if slot != ABSENT => self.trace[self.ring[slot as usize].step as usize],
            _ => 0.0,
        }
    }

    fn live(&self) -> usize {
        self.alive
    }

    fn evictions(&self) -> u64 {
        0
    }
}

impl<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize> Update for LazyTraces<P, CAP> {
    #[inline]
    fn read(&self, weights: &[f64], index: u32) -> f64 {
        let w = weights[index as usize];
        // Without live traces every position is absent: skip the map (a random access
        // into one `u32` per weight), as at an episode's first decision. With only fresh
        // ones the pending sum is +0.0 whether the trace is live or not, and `w + 0.0` is
        // `w` bit for bit unless `w` is −0.0 (with λ = 0, every read of a decision).
        if self.alive == 0 || (self.fresh && w.to_bits() != (-0.0f64).to_bits()) {
            return w;
        }
        let slot = self.position.as_ref()[index as usize];
        if slot == ABSENT {
            w
        } else {
            w + self.sums[self.ring[slot as usize].step as usize]
        }
    }

    fn check_decay(&self, decay: f64) -> Result<(), Error> {
        // A larger decay could keep a trace alive longer than the ring has slots.
        if decay <= self.max_decay {
            Ok(())
        } else {
            Err(Error::InvalidParameter {
                name: "trace decay",
                expected: "at most lambda · gamma per update for lazy traces",
            })
        }
    }

    fn update_then_decay(&mut self, weights: &mut [f64], step: f64, decay: f64) {
        let l = self.lifetime;
        // Expired slots are updated too: it keeps the loop branch-free, and nothing reads
        // them before `set` restarts them.
        for (t, e) in self.sums[..l].iter_mut().zip(&mut self.trace[..l]) {
            *t += step * *e;
            *e *= decay;
        }
        // The slot of the step `L` updates ago: expired by the decay just applied.
        self.cursor = if self.cursor + 1 == l {
            0
        } else {
            self.cursor + 1
        };
        while self.len > 0 && self.trace[self.ring[self.head].step as usize] < self.min_trace {
            self.pop(weights);
        }
        self.fresh = self.alive == 0;
    }

    #[inline]
    fn clear(&mut self, weights: &mut [f64], index: u32) {
        // Nothing to clear without live traces (always so with λ = 0 once the update has
        // expired the last decision's traces): skip the map.
        if self.alive == 0 {
            return;
        }
        let slot = self.position.as_ref()[index as usize];
        if slot != ABSENT {
            self.retire(weights, slot as usize);
        }
    }

    #[inline]
    fn set(&mut self, weights: &mut [f64], index: u32) {
        self.clear(weights, index);
        // This step's slot starts afresh (its previous step expired at the last update, at
        // the latest, so no live entry reads it); setting it again within the step
        // changes nothing, as no update came between.
        self.trace[self.cursor] = 1.0;
        self.sums[self.cursor] = 0.0;
        self.push(weights, index);
    }

    fn commit(&mut self, weights: &mut [f64], features: &[u32], n: usize, action: usize) {
        // Without live traces there is nothing to clear (with λ = 0 the update has just
        // expired the last decision's): skip the other actions' tiles.
        if self.alive > 0 {
            for (b, tiles) in features.chunks_exact(n).enumerate() {
                if b != action {
                    for &t in tiles {
                        self.clear(weights, t);
                    }
                }
            }
        }
        // `set` for every tile of `action`, with the step's slot started once: no live
        // entry reads it before its first set (see `set`).
        self.trace[self.cursor] = 1.0;
        self.sums[self.cursor] = 0.0;
        for &t in &features[action * n..(action + 1) * n] {
            self.clear(weights, t);
            self.push(weights, t);
        }
    }

    fn clear_all(&mut self, weights: &mut [f64]) {
        while self.len > 0 {
            self.pop(weights);
        }
        self.head = 0;
        self.cursor = 0;
        // Slots from `lifetime` on are never used.
        self.trace[..self.lifetime].fill(0.0);
        self.sums[..self.lifetime].fill(0.0);
        self.fresh = true;
    }

    fn add_pending(&self, weights: &mut [f64]) {
        let mut slot = self.head;
        for _ in 0..self.len {
            let e = self.ring[slot];
            if e.index != ABSENT {
                weights[e.index as usize] += self.sums[e.step as usize];
            }
            slot = self.next(slot);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lifetime_matches_repeated_multiplication() {
        assert_eq!(trace_lifetime(0.95, 0.01), Some(90));
        assert_eq!(trace_lifetime(0.5, 1.0), Some(1));
        assert_eq!(trace_lifetime(0.0, 0.01), Some(1));
        assert_eq!(trace_lifetime(0.999_99, 0.01), None);
        assert_eq!(trace_lifetime(1.0, 0.01), None);
    }

    #[test]
    fn rejects_too_small_capacity_and_bad_decay() {
        assert!(LazyTraces::<[u32; 4], 100>::new(0.95, 0.01, 2, [0; 4]).is_err());
        assert!(LazyTraces::<[u32; 4], 180>::new(0.95, 0.01, 2, [0; 4]).is_ok());
        assert!(LazyTraces::<[u32; 4], 180>::new(-0.1, 0.01, 2, [0; 4]).is_err());
        assert!(LazyTraces::<[u32; 4], 180>::new(0.0, 0.01, 2, [0; 4]).is_ok());
        assert!(LazyTraces::<[u32; 4], 180>::new(1.0, 0.01, 2, [0; 4]).is_err());
        assert!(LazyTraces::<[u32; 4], 180>::new(0.5, 0.0, 2, [0; 4]).is_err());
    }

    /// Pending updates, a decay that varies per update, expiry at the head and dead
    /// entries, by hand.
    #[test]
    fn pending_updates_by_hand() {
        // max decay 0.5, minimum 0.2: a trace lives 3 updates (1, 0.5, 0.25, then 0.125).
        let mut t = LazyTraces::<[u32; 4], 6>::new(0.5, 0.2, 2, [0; 4]).unwrap();
        assert_eq!(t.lifetime(), 3);
        let mut w = [0.0; 4];
        t.set(&mut w, 0);
        t.update_then_decay(&mut w, 1.0, 0.5);
        t.set(&mut w, 1);
        t.set(&mut w, 2);
        // A decay of 0.4 < 0.5 (an SMDP step): traces 0.2 and 0.4, updates 1.5 and 2.
        t.update_then_decay(&mut w, 2.0, 0.4);
        assert_eq!((t.get(0), t.get(1), t.get(2)), (0.2, 0.4, 0.4));
        assert_eq!(w, [0.0; 4]);
        assert_eq!(
            (t.read(&w, 0), t.read(&w, 1), t.read(&w, 3)),
            (2.0, 2.0, 0.0)
        );
        let mut current = w;
        t.add_pending(&mut current);
        assert_eq!(current, [2.0, 2.0, 2.0, 0.0]);
        // Clearing applies the pending update and leaves a dead entry.
        t.clear(&mut w, 1);
        assert_eq!((w[1], t.get(1), t.live()), (2.0, 0.0, 2));
        // Tile 0 expires (0.2 · 0.5 < 0.2) and is applied: 2 + 4 · 0.2.
        t.update_then_decay(&mut w, 4.0, 0.5);
        assert_eq!((w[0], t.get(0), t.live()), (2.0 + 4.0 * 0.2, 0.0, 1));
        assert_eq!(t.read(&w, 2), 2.0 + 4.0 * 0.4);
        assert!(t.check_decay(0.5).is_ok());
        assert!(t.check_decay(0.6).is_err());
        t.clear_all(&mut w);
        assert_eq!(w, [2.0 + 4.0 * 0.2, 2.0, 2.0 + 4.0 * 0.4, 0.0]);
        assert_eq!(t.live(), 0);
    }
}
