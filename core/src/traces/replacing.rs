//! Sparse replacing eligibility traces with a minimum trace and a bounded list: the eager
//! reference ([`super::Eager`]).

use super::{ABSENT, Traces, sealed::Update};
use crate::error::Error;
use core::fmt;

/// Replacing eligibility traces over a weight table, kept as a bounded list of the live
/// (index, trace) pairs plus a position map from weight index to list slot.
///
/// - A trace below `min_trace` is dropped (set to 0), as in Sutton's Mountain Car code
///   and the keepaway learner (default 0.01).
/// - **When the list is full**, setting a new trace evicts the live trace with the
///   smallest value (the earliest such entry in list order on ties). It is the entry that
///   would add least to future updates, and unlike tiles2-era code's `IncreaseMinTrace`
///   the eviction leaves the minimum trace unchanged for the rest of the run.
///   [`Traces::evictions`] counts these events, so an experiment can report
///   whether `CAP` was large enough (with λ = 0.95, γ = 1 and a minimum of 0.01 a trace
///   lives ⌈ln 0.01 / ln 0.95⌉ = 90 decisions, so 14 tiles need about 1260 slots).
///
/// # Storage
/// `CAP` list entries inline (16 bytes each), and a caller-provided position map `P`
/// of one `u32` per weight, because a map as large as a weight table (2^20 entries) must
/// be able to live on the heap or in a `static`, never on the stack.
pub struct ReplacingTraces<P, const CAP: usize> {
    live: heapless::Vec<(u32, f64), CAP>,
    position: P,
    min_trace: f64,
    evictions: u64,
}

impl<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize> ReplacingTraces<P, CAP> {
    /// Empty traces over `position.len()` weights; `position` is overwritten.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `min_trace` is not in `(0, 1]`, `CAP` is 0, or the
    /// position map is longer than `u32::MAX` entries.
    pub fn new(min_trace: f64, mut position: P) -> Result<Self, Error> {
        if !(min_trace > 0.0 && min_trace <= 1.0) {
            return Err(Error::InvalidParameter {
                name: "min_trace",
                expected: "0 < min_trace <= 1",
            });
        }
        if CAP == 0 || CAP >= ABSENT as usize || position.as_ref().len() >= ABSENT as usize {
            return Err(Error::InvalidParameter {
                name: "trace storage",
                expected: "0 < CAP and fewer than u32::MAX weights",
            });
        }
        position.as_mut().fill(ABSENT);
        Ok(Self {
            live: heapless::Vec::new(),
            position,
            min_trace,
            evictions: 0,
        })
    }

    fn remove_slot(&mut self, slot: usize) {
        let (index, _) = self.live.swap_remove(slot);
        let position = self.position.as_mut();
        position[index as usize] = ABSENT;
        if let Some(&(moved, _)) = self.live.get(slot) {
            position[moved as usize] = slot as u32;
        }
    }

    fn evict_smallest(&mut self) {
        let mut smallest = 0;
        for (slot, &(_, trace)) in self.live.iter().enumerate() {
            if trace < self.live[smallest].1 {
                smallest = slot;
            }
        }
        self.remove_slot(smallest);
        self.evictions += 1;
    }
}

impl<P, const CAP: usize> fmt::Debug for ReplacingTraces<P, CAP> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ReplacingTraces")
            .field("live", &self.live.len())
            .field("capacity", &CAP)
            .field("min_trace", &self.min_trace)
            .field("evictions", &self.evictions)
            .finish_non_exhaustive()
    }
}

impl<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize> Traces for ReplacingTraces<P, CAP> {
    fn get(&self, index: u32) -> f64 {
        match self.position.as_ref().get(index as usize) {
            Some(&slot) if slot != ABSENT => self.live[slot as usize].1,
            _ => 0.0,
        }
    }

    fn live(&self) -> usize {
        self.live.len()
    }

    fn evictions(&self) -> u64 {
        self.evictions
    }
}

impl<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize> Update for ReplacingTraces<P, CAP> {
    #[inline]
    fn read(&self, weights: &[f64], index: u32) -> f64 {
        weights[index as usize]
    }

    fn check_decay(&self, _: f64) -> Result<(), Error> {
        Ok(())
    }

    fn update_then_decay(&mut self, weights: &mut [f64], step: f64, decay: f64) {
        let mut slot = 0;
        while slot < self.live.len() {
            let (index, trace) = self.live[slot];
            weights[index as usize] += step * trace;
            let decayed = trace * decay;
            if decayed < self.min_trace {
                self.remove_slot(slot);
            } else {
                self.live[slot].1 = decayed;
                slot += 1;
            }
        }
    }

    fn clear(&mut self, _: &mut [f64], index: u32) {
        let slot = self.position.as_ref()[index as usize];
        if slot != ABSENT {
            self.remove_slot(slot as usize);
        }
    }

    fn set(&mut self, _: &mut [f64], index: u32) {
        let slot = self.position.as_ref()[index as usize];
        if slot != ABSENT {
            self.live[slot as usize].1 = 1.0;
            return;
        }
        if self.live.is_full() {
            self.evict_smallest();
        }
        let slot = self.live.len() as u32;
        // Cannot fail: a slot was freed above if the list was full.
        let _ = self.live.push((index, 1.0));
        self.position.as_mut()[index as usize] = slot;
    }

    fn clear_all(&mut self, _: &mut [f64]) {
        let position = self.position.as_mut();
        for &(index, _) in self.live.iter() {
            position[index as usize] = ABSENT;
        }
        self.live.clear();
    }

    fn add_pending(&self, _: &mut [f64]) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_clear_decay_and_evict() {
        let mut t = ReplacingTraces::<[u32; 8], 3>::new(0.1, [0; 8]).unwrap();
        let mut w = [0.0; 8];
        t.set(&mut w, 2);
        t.update_then_decay(&mut w, 0.0, 0.5);
        t.set(&mut w, 5);
        t.set(&mut w, 2);
        assert_eq!(t.live(), 2);
        t.update_then_decay(&mut w, 2.0, 0.5);
        assert_eq!((w[2], w[5]), (2.0, 2.0));
        assert_eq!((t.get(2), t.get(5)), (0.5, 0.5));
        t.update_then_decay(&mut w, 0.0, 0.5);
        t.set(&mut w, 5);
        t.set(&mut w, 7);
        // Full: the next new index evicts the smallest trace (index 2, 0.25).
        t.set(&mut w, 1);
        assert_eq!(t.evictions(), 1);
        assert_eq!(t.get(2), 0.0);
        assert_eq!(t.get(5), 1.0);
        t.clear(&mut w, 7);
        assert_eq!(t.get(7), 0.0);
        assert_eq!(t.live(), 2);
        // Decay below the minimum drops a trace and keeps the map consistent.
        t.update_then_decay(&mut w, 0.0, 0.1);
        t.set(&mut w, 3);
        t.update_then_decay(&mut w, 0.0, 0.1);
        assert_eq!(t.live(), 1);
        assert_eq!(t.get(3), 0.1);
        t.clear_all(&mut w);
        assert_eq!(t.live(), 0);
        t.set(&mut w, 1);
        assert_eq!(t.get(1), 1.0);
        assert_eq!(t.get(99), 0.0);
    }

    #[test]
    fn rejects_bad_minimum() {
        assert!(ReplacingTraces::<[u32; 4], 2>::new(0.0, [0; 4]).is_err());
        assert!(ReplacingTraces::<[u32; 4], 2>::new(f64::NAN, [0; 4]).is_err());
    }
}
