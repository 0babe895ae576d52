//! The per-decision cache of Value-Addition over a separable source
//! ([`crate::transfer::SourceQ::is_separable`]): each distinct (variable, value) pair of
//! the mapped source states gets its per-action term computed once.
//!
//! Keepaway 6v5 from 3v2 maps 100 states of 13 variables, but a variable's value depends
//! on only two or three of the kept players, so the 1300 pairs hold far fewer distinct
//! ones. Values are compared bit for bit, and a term is a pure function of its pair, so a
//! value served from the cache is the one the naive loop computes.

use crate::error::Error;

/// Hash slots (a power of two, at least twice [`ENTRIES`] so that probes stay short).
const SLOTS: usize = 4096;
/// The most distinct pairs cached per decision.
const ENTRIES: usize = 2048;
/// Room for the cached terms, in values (pairs × source actions). Pairs beyond it are
/// computed each time they occur, which costs time but changes no value.
const VALUES: usize = 8192;

/// Distinct (variable, value) pairs and their terms, cleared at every decision.
#[derive(Clone)]
pub(crate) struct TermCache {
    /// Entry index + 1 per slot; 0 is empty.
    slots: [u16; SLOTS],
    keys: [u64; ENTRIES],
    vars: [u8; ENTRIES],
    terms: [f64; VALUES],
    entries: usize,
    stride: usize,
}

impl core::fmt::Debug for TermCache {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("TermCache")
            .field("entries", &self.entries)
            .field("stride", &self.stride)
            .finish_non_exhaustive()
    }
}

impl TermCache {
    pub(crate) const fn new() -> Self {
        Self {
            slots: [0; SLOTS],
            keys: [0; ENTRIES],
            vars: [0; ENTRIES],
            terms: [0.0; VALUES],
            entries: 0,
            stride: 1,
        }
    }

    /// Empties the cache for a decision whose terms have `actions` values each.
    pub(crate) fn clear(&mut self, actions: usize) {
        if self.entries > 0 {
            self.slots.fill(0);
        }
        self.entries = 0;
        self.stride = actions.max(1);
    }

    /// Adds the term of `(var, x)` to `acc` (one value per action, `acc.len()` as given
    /// to [`TermCache::clear`]), computing it with `compute` unless it is cached;
    /// `scratch` holds a term that does not fit.
    ///
    /// # Errors
    /// Those of `compute`.
    pub(crate) fn add_term(
        &mut self,
        var: usize,
        x: f64,
        acc: &mut [f64],
        scratch: &mut [f64],
        compute: impl FnOnce(&mut [f64]) -> Result<(), Error>,
    ) -> Result<(), Error> {
        let bits = x.to_bits();
        let mut slot = slot_of(var, bits);
        let found = loop {
            match self.slots[slot] {
                0 => break None,
                e => {
                    let e = usize::from(e - 1);
                    if self.keys[e] == bits && usize::from(self.vars[e]) == var {
                        break Some(e);
                    }
                }
            }
            slot = (slot + 1) & (SLOTS - 1);
        };
        let n = self.stride;
        let term = match found {
            Some(e) => &self.terms[e * n..(e + 1) * n],
            None if self.entries < ENTRIES
                && (self.entries + 1) * n <= VALUES
                && var <= usize::from(u8::MAX) =>
            {
                let e = self.entries;
                let term = &mut self.terms[e * n..(e + 1) * n];
                compute(term)?;
                self.entries += 1;
                self.keys[e] = bits;
                self.vars[e] = var as u8;
                // `e < ENTRIES < u16::MAX`.
                self.slots[slot] = (e + 1) as u16;
                &*term
            }
            None => {
                let term = &mut scratch[..n];
                compute(term)?;
                &*term
            }
        };
        for (a, t) in acc.iter_mut().zip(term) {
            *a += t;
        }
        Ok(())
    }

    /// Distinct pairs cached since the last [`TermCache::clear`].
    pub(crate) fn entries(&self) -> usize {
        self.entries
    }
}

/// The first slot to probe for `(var, bits)`: a multiply-xorshift mix of both.
fn slot_of(var: usize, bits: u64) -> usize {
    let mut h = bits ^ (var as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    h ^= h >> 33;
    h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    h ^= h >> 33;
    (h as usize) & (SLOTS - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn computes_each_pair_once_and_sums_in_call_order() {
        let mut cache = TermCache::new();
        cache.clear(2);
        let mut calls = 0;
        let mut acc = [0.0; 2];
        let mut scratch = [0.0; 2];
        for &(v, x) in &[(0, 1.5), (1, 1.5), (0, 1.5), (0, -0.0), (0, 0.0), (1, 1.5)] {
            cache
                .add_term(v, x, &mut acc, &mut scratch, |t| {
                    calls += 1;
                    t[0] = x + v as f64;
                    t[1] = -x;
                    Ok(())
                })
                .unwrap();
        }
        // (0, 1.5), (1, 1.5), (0, -0.0) and (0, 0.0) are distinct: bits, not values.
        assert_eq!(calls, 4);
        assert_eq!(cache.entries(), 4);
        assert_eq!(acc, [1.5 + 2.5 + 1.5 + 0.0 + 0.0 + 2.5, -6.0]);
        cache.clear(2);
        assert_eq!(cache.entries(), 0);
    }

    #[test]
    fn a_full_cache_still_gives_every_term() {
        let mut cache = TermCache::new();
        cache.clear(16);
        let mut acc = [0.0; 16];
        let mut scratch = [0.0; 16];
        let pairs = VALUES / 16 + 10;
        for i in 0..pairs {
            cache
                .add_term(0, i as f64, &mut acc, &mut scratch, |t| {
                    t.fill(1.0);
                    Ok(())
                })
                .unwrap();
        }
        assert_eq!(cache.entries(), VALUES / 16);
        assert!(acc.iter().all(|&a| a == pairs as f64));
        let err = cache.add_term(0, -1.0, &mut acc, &mut scratch, |_| {
            Err(Error::NonFinite { what: "test" })
        });
        assert!(err.is_err());
    }
}
