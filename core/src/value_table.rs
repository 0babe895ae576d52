//! A frozen joint source with its values tabulated over its task's box: Value-Addition's
//! and Q-value reuse's source values read from a table instead of hashed tile by tile.
//!
//! With joint tilings ([`TileLayout::Joint`]), the tiles of a state `x` depend on it only
//! through the quantised `q_i = ⌊x_i / width_i · n⌋` ([`crate::tiles::quantize`]):
//! tiling `t`'s coordinate in dimension `i` is `⌊(q_i + t·(1 + 2i)) / n⌋`. A frozen
//! source's action values are therefore a function of the integer vector `q`, and
//! [`ValueTable`] computes them once, when it is built, for every `q` of the cells that
//! meet an [`ObservationBox`] (for Mountain Car 2D's own box with 14 tilings, 120 × 113
//! cells and 3 actions: 40,680 values, 325 KB; the box the paper's pool reaches from
//! Mountain Car 3D is 120 × 1441 cells, 4.2 MB). A mapped state then costs one
//! quantisation and one read instead of `n` hash chains and `n` scattered weight reads
//! per action.
//!
//! The table is also what Value-Addition compares mappings by: two mapped states in one
//! cell have the same values, so [`SourceQ::cell`] names the cell and each distinct cell of
//! a decision is scored once, in place ([`SourceQ::cell_values`]).
//!
//! Every tabulated value is computed by the code [`FrozenQ`] runs (the same tiles, summed
//! in tiling order), and a state outside the table is looked up by [`FrozenQ`] itself,
//! so a [`ValueTable`] gives the values of its source bit for bit (`tests/value_table.rs`
//! checks it on Mountain Car sources, inside and outside the box).

use crate::error::{Error, check_finite, check_len};
use crate::qfunction::{MAX_INPUTS, QMeta, TileLayout};
use crate::reading::Recognition;
use crate::recognition::ObservationBox;
use crate::tiles::coords::quantize_one;
use crate::tiles::fast;
use crate::tiles::quantize;
use crate::transfer::{FrozenQ, JOINT_SOURCE_TILES, SourceQ};

/// A [`FrozenQ`] with a joint layout whose values over an [`ObservationBox`] are read
/// from caller storage (see the [module](self)). Recognition ([`SourceQ::recognizes`])
/// is the source's.
#[derive(Debug, Clone)]
pub struct ValueTable<'a, W, S, V = &'static [u8]> {
    source: &'a FrozenQ<W, V>,
    /// The smallest tabulated `q` of each input.
    low: [i64; MAX_INPUTS],
    /// How many `q` of each input are tabulated.
    extent: [usize; MAX_INPUTS],
    /// `values[cell · actions + a]`, cells in row-major order of `q − low` (the last
    /// input fastest).
    values: S,
}

// `ValueTable::new` accepts sources of up to `JOINT_SOURCE_TILES` tiles for all
// actions, which the incremental tiling must hold.
const _: () = assert!(JOINT_SOURCE_TILES <= fast::CELL_TILES);

/// The quantised range of each input of `meta` over `bounds` (its smallest `q` and how
/// many), and the values the cells hold (one per cell and action).
type Cells = ([i64; MAX_INPUTS], [usize; MAX_INPUTS], usize);

/// [`Cells`] of `meta` over `bounds`, with the errors of [`ValueTable::storage_len`].
fn cells(meta: &QMeta, bounds: &ObservationBox) -> Result<Cells, Error> {
    let d = meta.num_inputs as usize;
    check_len("value table box", d, bounds.len())?;
    let too_large = Error::InvalidParameter {
        name: "value table box",
        expected: "a box whose cells (quantised states) fit usize",
    };
    let (mut low, mut extent) = ([0i64; MAX_INPUTS], [0usize; MAX_INPUTS]);
    let mut total = 1usize;
    for i in 0..d {
        let w = meta.tile_widths[i];
        let mut q = [0i64; 2];
        quantize(
            meta.num_tilings,
            &[bounds.low()[i] / w, bounds.high()[i] / w],
            &mut q,
        )?;
        let span = q[1]
            .checked_sub(q[0])
            .and_then(|s| usize::try_from(s).ok())
            .and_then(|s| s.checked_add(1))
            .ok_or(too_large)?;
        low[i] = q[0];
        extent[i] = span;
        total = total.checked_mul(span).ok_or(too_large)?;
    }
    let len = total
        .checked_mul(meta.num_actions as usize)
        .ok_or(too_large)?;
    Ok((low, extent, len))
}

impl<'a, W, S, V> ValueTable<'a, W, S, V>
where
    W: AsRef<[f64]> + AsMut<[f64]>,
    S: AsRef<[f64]> + AsMut<[f64]>,
    V: AsRef<[u8]>,
{
    /// Values of storage a table over `bounds` (in state units) of a source described by
    /// `meta` needs: one per action and cell (quantised state) meeting the box.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless the box has one range per input;
    /// [`Error::InvalidParameter`] when the count overflows `usize`; the errors of
    /// [`quantize`] for bounds too large to quantise.
    pub fn storage_len(meta: &QMeta, bounds: &ObservationBox) -> Result<usize, Error> {
        cells(meta, bounds).map(|c| c.2)
    }

    /// Tabulates the values of `source` for every state in `bounds`, in `values`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] when the source is not joint or has more tiles than
    /// a source lookup handles at once ([`JOINT_SOURCE_TILES`] for all actions); the
    /// errors of [`ValueTable::storage_len`]; [`Error::LengthMismatch`] unless `values`
    /// has [`ValueTable::storage_len`] values.
    pub fn new(
        source: &'a FrozenQ<W, V>,
        bounds: &ObservationBox,
        mut values: S,
    ) -> Result<Self, Error> {
        let meta = source.meta();
        if meta.layout != TileLayout::Joint
            || meta.num_actions as usize * meta.tiles_per_action() > JOINT_SOURCE_TILES
        {
            return Err(Error::InvalidParameter {
                name: "value table source",
                expected: "a joint tile layout with at most JOINT_SOURCE_TILES tiles for all actions",
            });
        }
        let (low, extent, len) = cells(meta, bounds)?;
        check_len("value table storage", len, values.as_ref().len())?;
        let d = meta.num_inputs as usize;
        let actions = meta.num_actions as usize;
        let mut rows = values.as_mut().chunks_exact_mut(actions);
        // `cells` bounded every bound's `q` and the cell count; the check above bounded
        // the tiles of all actions by `JOINT_SOURCE_TILES ≤ CELL_TILES`.
        fast::for_each_cell_action_tiles(
            meta.hash_bits,
            meta.num_tilings,
            &low[..d],
            &extent[..d],
            actions,
            |tiles| {
                if let Some(out) = rows.next() {
                    source.values_of_tiles(tiles, out);
                }
            },
        );
        Ok(Self {
            source,
            low,
            extent,
            values,
        })
    }

    /// The source whose values are tabulated.
    pub fn source(&self) -> &'a FrozenQ<W, V> {
        self.source
    }
}

impl<W, S, V> SourceQ for ValueTable<'_, W, S, V>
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

    /// The source's values: read from the table for a state whose cell is in it, from
    /// the source otherwise.
    fn values(&self, state: &[f64], out: &mut [f64]) -> Result<(), Error> {
        check_len("source values", self.num_actions(), out.len())?;
        match self.cell(state)?.and_then(|c| self.cell_values(c)) {
            Some(values) => out.copy_from_slice(values),
            None => self.source.values(state, out)?,
        }
        Ok(())
    }

    fn tabulated_cells(&self) -> bool {
        true
    }

    /// The cell's index in row-major order of `q − low`, `None` outside the table.
    fn cell(&self, state: &[f64]) -> Result<Option<usize>, Error> {
        let meta = self.source.meta();
        check_len("source state", self.num_inputs(), state.len())?;
        check_finite("source state", state)?;
        let n = f64::from(meta.num_tilings);
        let mut cell = 0usize;
        let mut inside = true;
        for (i, &x) in state.iter().enumerate() {
            // Scaled and quantised in input order as `FrozenQ::values` does, so that a
            // state it refuses is refused here with the same error.
            let q = quantize_one(n, x / meta.tile_widths[i])?;
            match usize::try_from(q - self.low[i]) {
                Ok(r) if r < self.extent[i] => cell = cell * self.extent[i] + r,
                _ => inside = false,
            }
        }
        Ok(inside.then_some(cell))
    }

    fn cell_values(&self, cell: usize) -> Option<&[f64]> {
        let n = self.num_actions();
        self.values.as_ref().get(cell.checked_mul(n)?..)?.get(..n)
    }

    fn can_recognize(&self, recognition: Recognition) -> bool {
        self.source.can_recognize(recognition)
    }

    fn recognizes(&self, state: &[f64], recognition: Recognition) -> Result<bool, Error> {
        self.source.recognizes(state, recognition)
    }
}
