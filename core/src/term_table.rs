//! A frozen per-variable source with its terms tabulated: Value-Addition's source values
//! read from a table instead of hashed tile by tile.
//!
//! With one-dimensional tilings per variable ([`TileLayout::PerVariable`]), the term of
//! variable `v` at value `x` (the sum of its `n` tiles' weights for each action) depends on
//! `x` only through the quantised `q = ⌊x / width_v · n⌋` ([`crate::tiles::quantize`]):
//! tiling `t`'s coordinate is `⌊(q + t) / n⌋`. A frozen source's terms are therefore a
//! function of `(v, q)`, and [`TermTable`] computes each of them once, when it is built,
//! for every `q` in `0..widths · n`. A decision then costs one table read per (mapping,
//! variable) instead of `n` tile hashes and weight reads per action.
//!
//! Every tabulated term is computed by the code [`FrozenQ`] runs (tilings summed in order
//! from 0.0), and a value outside the table is computed by [`FrozenQ`] itself, so a
//! [`TermTable`] gives the values of its source bit for bit
//! (`tests/term_table.rs` checks it on keepaway sources).
//!
//! Keepaway 3v2 from the paper's widths (3 m, 10°) with `widths = 18` (angles up to 180°,
//! distances up to 54 m) needs 13 × 18 × 32 × 3 = 22,464 values (180 KB) per keeper.

use crate::error::{Error, check_finite, check_len};
use crate::qfunction::{QMeta, TileLayout};
use crate::reading::Recognition;
use crate::sarsa::MAX_ACTIONS;
use crate::tiles::quantize;
use crate::transfer::{FrozenQ, SourceQ};

/// A [`FrozenQ`] with a per-variable layout whose terms for values in
/// `[0, widths)` tile widths are read from caller storage (see the [module](self)).
/// Recognition ([`SourceQ::recognizes`]) is the source's.
#[derive(Debug, Clone)]
pub struct TermTable<'a, W, S, V = &'static [u8]> {
    source: &'a FrozenQ<W, V>,
    /// Quantised values tabulated per variable: `q` in `0..quanta`.
    quanta: usize,
    /// `terms[(v · quanta + q) · actions + a]`.
    terms: S,
}

impl<'a, W, S, V> TermTable<'a, W, S, V>
where
    W: AsRef<[f64]> + AsMut<[f64]>,
    S: AsRef<[f64]> + AsMut<[f64]>,
    V: AsRef<[u8]>,
{
    /// Values of storage a table of `widths` tile widths over a source described by
    /// `meta` needs: `num_inputs · widths · num_tilings · num_actions`; `None` on overflow.
    pub fn storage_len(meta: &QMeta, widths: u32) -> Option<usize> {
        (meta.num_inputs as usize)
            .checked_mul(widths as usize)?
            .checked_mul(meta.num_tilings as usize)?
            .checked_mul(meta.num_actions as usize)
    }

    /// Tabulates the terms of `source` for every variable's values from 0 up to (not
    /// including) `widths` of its tile widths, in `terms`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] when the source is not per-variable or `widths` is 0
    /// or too large to index; [`Error::LengthMismatch`] unless `terms` has
    /// [`TermTable::storage_len`] values.
    pub fn new(source: &'a FrozenQ<W, V>, widths: u32, mut terms: S) -> Result<Self, Error> {
        let meta = source.meta();
        let too_large = Error::InvalidParameter {
            name: "term table widths",
            expected: "at least 1, and the table's size must fit usize",
        };
        if meta.layout != TileLayout::PerVariable {
            return Err(Error::InvalidParameter {
                name: "term table source",
                expected: "a per-variable tile layout",
            });
        }
        if widths == 0 {
            return Err(too_large);
        }
        let quanta = (widths as usize)
            .checked_mul(meta.num_tilings as usize)
            .filter(|&q| i64::try_from(q).is_ok())
            .ok_or(too_large)?;
        let len = Self::storage_len(meta, widths).ok_or(too_large)?;
        check_len("term table storage", len, terms.as_ref().len())?;
        let actions = meta.num_actions as usize;
        for (row, out) in terms.as_mut().chunks_exact_mut(actions).enumerate() {
            let (v, q) = (row / quanta, row % quanta);
            source.quantized_term(v, q as i64, out);
        }
        Ok(Self {
            source,
            quanta,
            terms,
        })
    }

    /// The source whose terms are tabulated.
    pub fn source(&self) -> &'a FrozenQ<W, V> {
        self.source
    }

    /// The term of variable `v` (below `num_inputs`) at `x` for every action, `out`
    /// already checked to have one value per action.
    fn term(&self, v: usize, x: f64, out: &mut [f64]) -> Result<(), Error> {
        let meta = self.source.meta();
        let mut q = [0i64; 1];
        quantize(meta.num_tilings, &[x / meta.tile_widths[v]], &mut q)?;
        match usize::try_from(q[0]) {
            Ok(q) if q < self.quanta => {
                let start = (v * self.quanta + q) * out.len();
                out.copy_from_slice(&self.terms.as_ref()[start..start + out.len()]);
            }
            _ => self.source.quantized_term(v, q[0], out),
        }
        Ok(())
    }
}

impl<W, S, V> SourceQ for TermTable<'_, W, S, V>
where
    W: AsRef<[f64]> + AsMut<[f64]>,
    S: AsRef<[f64]> + AsMut<[f64]>,
    V: AsRef<[u8]>,
{
    fn num_actions(&self) -> usize {
        self.source.num_actions()
    }

    fn num_inputs(&self) -> usize {
        self.source.num_inputs()
    }

    /// The source's values: the terms in variable order, added to 0.0 (as
    /// [`FrozenQ`] adds them).
    fn values(&self, state: &[f64], out: &mut [f64]) -> Result<(), Error> {
        check_len("source state", self.num_inputs(), state.len())?;
        check_len("source values", self.num_actions(), out.len())?;
        check_finite("source state", state)?;
        out.fill(0.0);
        let mut term = [0.0; MAX_ACTIONS];
        let term = &mut term[..out.len()];
        for (v, &x) in state.iter().enumerate() {
            self.term(v, x, term)?;
            for (o, t) in out.iter_mut().zip(term.iter()) {
                *o += t;
            }
        }
        Ok(())
    }

    fn is_separable(&self) -> bool {
        true
    }

    fn tabulated_terms(&self) -> bool {
        true
    }

    fn variable_term(&self, variable: usize, x: f64, out: &mut [f64]) -> Result<(), Error> {
        if variable >= self.num_inputs() {
            return Err(Error::InvalidParameter {
                name: "source variable term",
                expected: "a per-variable layout and a variable below num_inputs",
            });
        }
        check_len("source term", self.num_actions(), out.len())?;
        check_finite("source state", &[x])?;
        self.term(variable, x, out)
    }

    fn can_recognize(&self, recognition: Recognition) -> bool {
        self.source.can_recognize(recognition)
    }

    fn recognizes(&self, state: &[f64], recognition: Recognition) -> Result<bool, Error> {
        self.source.recognizes(state, recognition)
    }
}
