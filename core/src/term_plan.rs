//! The static plan of Value-Addition over a separable source for a pool whose mappings
//! name the quantity each source variable reads ([`StateMapping::variable_id`]).
//!
//! Keepaway 6v5 from 3v2 maps 100 states of 13 variables, but the 1300 (mapping,
//! variable) pairs read only 193 quantities of the target state (the holder's distance
//! to the centre is one of them, shared by all 100). The plan lists those quantities
//! once, with the first mapping that reads each, and for every pair the quantity it
//! reads. A decision computes the 193 variables and their terms, and then sums each
//! mapping's terms by index, in variable order, as the naive loop does: the values are
//! the naive loop's bit for bit. A term is read from a tabulated source
//! ([`crate::transfer::SourceQ::tabulated_terms`]); from any other it is looked up by
//! its value in the per-decision [`crate::term_cache`], since quantities of one variable
//! often have equal values (the minima over two taker sets with the same nearest taker)
//! and a frozen source hashes 32 tiles per action for each term: 193 probes of the cache
//! instead of 1300.
//!
//! The plan shares the cache's capacity `E`: at most `E` quantities and `2E` pairs
//! (`6E` bytes). A pool that does not fit, or whose mappings give no ids, has no plan and
//! takes the cache alone.

use crate::mapping::{InterTaskMapping, StateMapping};

/// Quantities and, per (mapping, variable) pair, the quantity it reads.
#[derive(Clone)]
pub(crate) struct TermPlan<const E: usize> {
    /// The quantity of each pair, mapping-major, two pairs per row.
    index: [[u16; 2]; E],
    /// Per quantity, the first mapping that reads it times 32 plus its variable.
    reads: [u16; E],
    /// At most `E ≤ 16384`.
    quantities: u16,
    /// Mappings × variables, at most `2E`.
    pairs: u16,
    /// Source variables per mapping, at most 32; 0 when there is no plan.
    width: u8,
}

impl<const E: usize> core::fmt::Debug for TermPlan<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("TermPlan")
            .field("quantities", &self.quantities)
            .field("width", &self.width)
            .finish_non_exhaustive()
    }
}

impl<const E: usize> TermPlan<E> {
    /// No plan.
    const fn none() -> Self {
        Self {
            index: [[0; 2]; E],
            reads: [0; E],
            quantities: 0,
            pairs: 0,
            width: 0,
        }
    }

    /// The plan of `maps` for a source of `width` variables, or no plan (see
    /// [`TermPlan::is_ready`]) when a mapping gives no id, the pool has more than 128
    /// mappings or variables beyond 32, or the quantities or pairs exceed the capacity.
    pub(crate) fn new<S: StateMapping>(maps: &[InterTaskMapping<S>], width: usize) -> Self {
        let pairs = maps.len() * width;
        if width == 0 || width > 32 || maps.len() > 128 || pairs > 2 * E {
            return Self::none();
        }
        let mut plan = Self::none();
        for (m, map) in maps.iter().enumerate() {
            for v in 0..width {
                let Some(id) = map.state.variable_id(v) else {
                    return Self::none();
                };
                let known = plan
                    .quantities()
                    .position(|(first, w)| w == v && maps[first].state.variable_id(v) == Some(id));
                let k = match known {
                    Some(k) => k,
                    None if plan.len() < E => {
                        let k = plan.len();
                        // `m < 128` and `v < 32`: 12 bits.
                        plan.reads[k] = (m * 32 + v) as u16;
                        plan.quantities += 1;
                        k
                    }
                    None => return Self::none(),
                };
                // `k < E ≤ 16384`.
                plan.index.as_flattened_mut()[m * width + v] = k as u16;
            }
        }
        // `pairs ≤ 2E ≤ 32768` and `width ≤ 32`.
        plan.pairs = pairs as u16;
        plan.width = width as u8;
        plan
    }

    /// Whether the pool has a plan.
    pub(crate) fn is_ready(&self) -> bool {
        self.width > 0
    }

    /// The quantities in order, each as (the first mapping that reads it, its variable).
    pub(crate) fn quantities(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.reads[..self.len()]
            .iter()
            .map(|&r| (usize::from(r) / 32, usize::from(r) % 32))
    }

    /// The number of quantities.
    pub(crate) fn len(&self) -> usize {
        usize::from(self.quantities)
    }

    /// Per mapping in pool order, the quantity each source variable reads.
    pub(crate) fn rows(&self) -> impl Iterator<Item = &[u16]> + '_ {
        self.index.as_flattened()[..usize::from(self.pairs)]
            .chunks_exact(usize::from(self.width.max(1)))
    }
}
