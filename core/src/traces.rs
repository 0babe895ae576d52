//! Sparse replacing eligibility traces with a minimum trace and a bounded list.

use crate::error::Error;

/// Marks a weight that has no live trace in the position map.
const ABSENT: u32 = u32::MAX;

/// Replacing eligibility traces over a weight table, kept as a bounded list of the live
/// (index, trace) pairs plus a position map from weight index to list slot.
///
/// - A trace below `min_trace` is dropped (set to 0), as in Sutton's Mountain Car code
///   and the keepaway learner (default 0.01).
/// - **When the list is full**, setting a new trace evicts the live trace with the
///   smallest value (the earliest such entry in list order on ties). It is the entry that
///   would add least to future updates, and unlike tiles2-era code's `IncreaseMinTrace`
///   the eviction leaves the minimum trace unchanged for the rest of the run.
///   [`ReplacingTraces::evictions`] counts these events, so an experiment can report
///   whether `CAP` was large enough (with λ = 0.95, γ = 1 and a minimum of 0.01 a trace
///   lives ⌈ln 0.01 / ln 0.95⌉ = 90 decisions, so 14 tiles need about 1260 slots).
///
/// # Storage
/// `CAP` list entries inline (16 bytes each), and a caller-provided position map `P`
/// of one `u32` per weight, because a map as large as a weight table (2^20 entries) must
/// be able to live on the heap or in a `static`, never on the stack.
#[derive(Debug)]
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

    /// The number of weights covered.
    pub fn len_weights(&self) -> usize {
        self.position.as_ref().len()
    }

    /// The number of live traces.
    pub fn live(&self) -> usize {
        self.live.len()
    }

    /// How many times a full list evicted its smallest trace.
    pub fn evictions(&self) -> u64 {
        self.evictions
    }

    /// The trace of weight `index` (0 when it has none or is out of range).
    pub fn get(&self, index: u32) -> f64 {
        match self.position.as_ref().get(index as usize) {
            Some(&slot) if slot != ABSENT => self.live[slot as usize].1,
            _ => 0.0,
        }
    }

    /// Sets the trace of `index` to `value` (replacing, not accumulating).
    ///
    /// `index` must be below [`ReplacingTraces::len_weights`]; the agent validates
    /// features before calling.
    pub(crate) fn set(&mut self, index: u32, value: f64) {
        let slot = self.position.as_ref()[index as usize];
        if slot != ABSENT {
            self.live[slot as usize].1 = value;
            return;
        }
        if self.live.is_full() {
            self.evict_smallest();
        }
        let slot = self.live.len() as u32;
        // Cannot fail: a slot was freed above if the list was full.
        let _ = self.live.push((index, value));
        self.position.as_mut()[index as usize] = slot;
    }

    /// Drops the trace of `index`, if any.
    pub(crate) fn clear(&mut self, index: u32) {
        let slot = self.position.as_ref()[index as usize];
        if slot != ABSENT {
            self.remove_slot(slot as usize);
        }
    }

    /// Drops every trace.
    pub fn clear_all(&mut self) {
        let position = self.position.as_mut();
        for &(index, _) in self.live.iter() {
            position[index as usize] = ABSENT;
        }
        self.live.clear();
    }

    /// Adds `step · e_i` to every weight `i` with a live trace `e_i`, then multiplies every
    /// trace by `decay` and drops those that fall below the minimum: the weight update of
    /// one TD error fused with the decay that precedes the next action's trace.
    pub(crate) fn update_then_decay(&mut self, weights: &mut [f64], step: f64, decay: f64) {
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

    /// Iterates over the live (index, trace) pairs in list order.
    pub fn iter(&self) -> impl Iterator<Item = (u32, f64)> + '_ {
        self.live.iter().copied()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_clear_decay_and_evict() {
        let mut t = ReplacingTraces::<[u32; 8], 3>::new(0.1, [0; 8]).unwrap();
        t.set(2, 1.0);
        t.set(5, 0.5);
        t.set(2, 1.0);
        assert_eq!(t.live(), 2);
        let mut w = [0.0; 8];
        t.update_then_decay(&mut w, 2.0, 0.5);
        assert_eq!(w[2], 2.0);
        assert_eq!(w[5], 1.0);
        assert_eq!(t.get(2), 0.5);
        assert_eq!(t.get(5), 0.25);
        t.set(7, 1.0);
        // Full: the next new index evicts the smallest trace (index 5).
        t.set(1, 1.0);
        assert_eq!(t.evictions(), 1);
        assert_eq!(t.get(5), 0.0);
        assert_eq!(t.get(2), 0.5);
        t.clear(7);
        assert_eq!(t.get(7), 0.0);
        assert_eq!(t.live(), 2);
        // Decay below the minimum drops the trace and keeps the map consistent.
        t.update_then_decay(&mut w, 0.0, 0.1);
        assert_eq!(t.live(), 1);
        assert_eq!(t.get(1), 0.1);
        t.clear_all();
        assert_eq!(t.live(), 0);
        t.set(1, 1.0);
        assert_eq!(t.get(1), 1.0);
    }

    #[test]
    fn rejects_bad_minimum() {
        assert!(ReplacingTraces::<[u32; 4], 2>::new(0.0, [0; 4]).is_err());
        assert!(ReplacingTraces::<[u32; 4], 2>::new(f64::NAN, [0; 4]).is_err());
    }
}
