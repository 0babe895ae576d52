//! The per-decision cache of Value-Addition over a separable source
//! ([`crate::transfer::SourceQ::is_separable`]): each distinct (variable, value) pair of
//! the mapped source states gets its per-action term computed once.
//!
//! Keepaway 6v5 from 3v2 maps 100 states of 13 variables, but a variable's value depends
//! on only two or three of the kept players, so the 1300 pairs hold far fewer distinct
//! ones. Values are compared bit for bit, and a term is a pure function of its pair, so a
//! value served from the cache is the one the naive loop computes.

//!
//! The capacity is a const generic `E` (the most distinct pairs), so that a transfer
//! that never meets a separable source (Mountain Car) carries no cache at all (`E = 0`):
//! `2E` hash slots and room for `4E` term values (pairs × source actions). Pairs beyond
//! either are computed each time they occur, which costs time but changes no value.

use crate::error::Error;

/// The desktop capacity of the cache in distinct pairs (Keepaway 6v5 from 3v2 meets at
/// most 100 × 13 = 1300 of 3 actions each): 4096 slots, 8192 values, 90,128 bytes.
pub const TERM_CACHE_ENTRIES: usize = 2048;

/// The largest accepted capacity: entry indices + 1 must fit the `u16` slots.
pub(crate) const MAX_TERM_CACHE_ENTRIES: usize = 16384;

/// Whether `E` is a usable capacity: 0 (no cache) or a power of two up to
/// [`MAX_TERM_CACHE_ENTRIES`].
pub(crate) const fn valid_entries(e: usize) -> bool {
    e == 0 || (e.is_power_of_two() && e <= MAX_TERM_CACHE_ENTRIES)
}

/// Distinct (variable, value) pairs and their terms, cleared at every decision: at most
/// `E` pairs (0 or a power of two, see [`valid_entries`]), `2E` hash slots, `4E` values.
#[derive(Clone)]
pub(crate) struct TermCache<const E: usize> {
    /// Entry index + 1 per slot, two slots per row; 0 is empty.
    slots: [[u16; 2]; E],
    keys: [u64; E],
    vars: [u8; E],
    /// The terms, four values per row.
    terms: [[f64; 4]; E],
    entries: usize,
    /// Rows of the last [`TermCache::plan_rows`] (0 after [`TermCache::clear`]).
    planned: usize,
    stride: usize,
}

impl<const E: usize> core::fmt::Debug for TermCache<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("TermCache")
            .field("entries", &self.entries)
            .field("planned", &self.planned)
            .field("stride", &self.stride)
            .finish_non_exhaustive()
    }
}

impl<const E: usize> TermCache<E> {
    /// Hash slots: a power of two (or 0), twice the entries so that probes stay short.
    const SLOTS: usize = 2 * E;
    /// Room for the cached terms, in values.
    const VALUES: usize = 4 * E;

    pub(crate) const fn new() -> Self {
        Self {
            slots: [[0; 2]; E],
            keys: [0; E],
            vars: [0; E],
            terms: [[0.0; 4]; E],
            entries: 0,
            planned: 0,
            stride: 1,
        }
    }

    /// Empties the cache for a decision whose terms have `actions` values each.
    pub(crate) fn clear(&mut self, actions: usize) {
        if self.entries > 0 {
            self.slots.as_flattened_mut().fill(0);
        }
        self.entries = 0;
        self.planned = 0;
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
        let n = self.stride;
        let mut compute = Some(compute);
        let term = match self.entry(var, x, |t| compute.take().map_or(Ok(()), |f| f(t)))? {
            Some(e) => &self.terms.as_flattened()[e * n..(e + 1) * n],
            None => {
                let term = &mut scratch[..n];
                if let Some(f) = compute {
                    f(term)?;
                }
                &*term
            }
        };
        for (a, t) in acc.iter_mut().zip(term) {
            *a += t;
        }
        Ok(())
    }

    /// The entry of `(var, x)`, its term computed with `compute` if it is new; `None`
    /// (and `compute` not called) when the cache is full, so the caller computes it.
    ///
    /// # Errors
    /// Those of `compute`.
    pub(crate) fn entry(
        &mut self,
        var: usize,
        x: f64,
        compute: impl FnOnce(&mut [f64]) -> Result<(), Error>,
    ) -> Result<Option<usize>, Error> {
        if E == 0 {
            return Ok(None);
        }
        let n = self.stride;
        let bits = x.to_bits();
        let slots = self.slots.as_flattened_mut();
        let mut slot = slot_of(var, bits, Self::SLOTS);
        loop {
            match slots[slot] {
                0 => break,
                e => {
                    let e = usize::from(e - 1);
                    if self.keys[e] == bits && usize::from(self.vars[e]) == var {
                        return Ok(Some(e));
                    }
                }
            }
            slot = (slot + 1) & (Self::SLOTS - 1);
        }
        let e = self.entries;
        if e >= E || (e + 1) * n > Self::VALUES || var > usize::from(u8::MAX) {
            return Ok(None);
        }
        compute(&mut self.terms.as_flattened_mut()[e * n..(e + 1) * n])?;
        self.entries += 1;
        self.keys[e] = bits;
        self.vars[e] = var as u8;
        // `e < E ≤ MAX_TERM_CACHE_ENTRIES < u16::MAX`.
        slots[slot] = (e + 1) as u16;
        Ok(Some(e))
    }

    /// The terms of the cached entries in order, [`TermCache::clear`]'s `actions` values
    /// each.
    pub(crate) fn terms(&self) -> &[f64] {
        &self.terms.as_flattened()[..self.entries * self.stride]
    }

    /// Distinct pairs cached since the last [`TermCache::clear`], or the rows of the last
    /// [`TermCache::plan_rows`].
    pub(crate) fn entries(&self) -> usize {
        self.entries + self.planned
    }

    /// The storage as `rows` rows of `actions` values, for a decision by the static plan
    /// ([`crate::term_plan`]) over a tabulated source, which fills row `k` with quantity
    /// `k`'s term; `None` when they do not fit the `4E` values. Drops the cached pairs.
    pub(crate) fn plan_rows(&mut self, rows: usize, actions: usize) -> Option<&mut [f64]> {
        let len = rows.checked_mul(actions)?;
        if len > Self::VALUES {
            return None;
        }
        self.clear(actions);
        self.planned = rows;
        Some(&mut self.terms.as_flattened_mut()[..len])
    }
}

/// The first slot to probe for `(var, bits)` among `slots` (a power of two): a
/// multiply-xorshift mix of both.
fn slot_of(var: usize, bits: u64, slots: usize) -> usize {
    let mut h = bits ^ (var as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    h ^= h >> 33;
    h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    h ^= h >> 33;
    (h as usize) & (slots - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn computes_each_pair_once_and_sums_in_call_order() {
        let mut cache = TermCache::<TERM_CACHE_ENTRIES>::new();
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
        let mut cache = TermCache::<TERM_CACHE_ENTRIES>::new();
        cache.clear(16);
        let mut acc = [0.0; 16];
        let mut scratch = [0.0; 16];
        let values = TermCache::<TERM_CACHE_ENTRIES>::VALUES;
        assert_eq!(values, 8192);
        let pairs = values / 16 + 10;
        for i in 0..pairs {
            cache
                .add_term(0, i as f64, &mut acc, &mut scratch, |t| {
                    t.fill(1.0);
                    Ok(())
                })
                .unwrap();
        }
        assert_eq!(cache.entries(), values / 16);
        assert!(acc.iter().all(|&a| a == pairs as f64));
        let err = cache.add_term(0, -1.0, &mut acc, &mut scratch, |_| {
            Err(Error::NonFinite { what: "test" })
        });
        assert!(err.is_err());
    }

    #[test]
    fn no_cache_computes_every_time() {
        let mut cache = TermCache::<0>::new();
        cache.clear(2);
        let (mut acc, mut scratch, mut calls) = ([0.0; 2], [0.0; 2], 0);
        for _ in 0..3 {
            cache
                .add_term(0, 1.0, &mut acc, &mut scratch, |t| {
                    calls += 1;
                    t.fill(0.5);
                    Ok(())
                })
                .unwrap();
        }
        assert_eq!((calls, cache.entries(), acc), (3, 0, [1.5, 1.5]));
        assert_eq!(core::mem::size_of::<TermCache<0>>(), 24);
        assert!(valid_entries(0) && valid_entries(1024) && !valid_entries(3));
    }
}
