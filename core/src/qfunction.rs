//! Linear action values over tiles, and the shape that describes them.
//!
//! [`LinearQ`] holds the weights; [`QMeta`] is everything else needed to evaluate them
//! again (the tile coder and the action count), so the model owns its shape and the
//! [`crate::snapshot`] format only stores it. [`JointFeatures`] is the tile coder of a
//! joint tiling over scaled state variables; it describes itself as a [`QMeta`]
//! ([`JointFeatures::meta`]), so a frozen source carries the scaling it was trained with.

use crate::episode::Features;
use crate::error::{Error, check_finite, check_len};
use crate::sarsa::MAX_ACTIONS;
use crate::tiles::{HashedTiles, JointTiling, TileIndexer, TileMemo};

/// A linear action-value function over binary tile features: `Q(s, a)` is the sum of the
/// weights of the tiles active for `(s, a)`.
///
/// # Storage
/// The weight table is a caller-provided `W: AsRef<[f64]> + AsMut<[f64]>` rather than a
/// const-generic array: a table of 2^20 weights (8 MiB) cannot be built on a stack, and a
/// generic buffer lets an embedded user hand over a `static mut` array or a slice while a
/// hosted user passes a `Vec<f64>` or `Box<[f64]>`, with one code path for both.
#[derive(Debug, Clone)]
pub struct LinearQ<W> {
    weights: W,
}

impl<W: AsRef<[f64]> + AsMut<[f64]>> LinearQ<W> {
    /// All-zero weights over `weights` (overwritten).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an empty table or one of `u32::MAX` weights or more
    /// (tile indices are `u32`).
    pub fn zeroed(mut weights: W) -> Result<Self, Error> {
        check_size(weights.as_ref().len())?;
        weights.as_mut().fill(0.0);
        Ok(Self { weights })
    }

    /// Keeps the given weights (for a resumed or loaded agent).
    ///
    /// # Errors
    /// As [`LinearQ::zeroed`], and [`Error::NonFinite`] if a weight is NaN or infinite.
    pub fn from_weights(weights: W) -> Result<Self, Error> {
        check_size(weights.as_ref().len())?;
        check_finite("weights", weights.as_ref())?;
        Ok(Self { weights })
    }

    /// The sum of the weights of `tiles`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if a tile index is outside the table.
    pub fn value(&self, tiles: &[u32]) -> Result<f64, Error> {
        self.check_tiles(tiles)?;
        Ok(self.value_of_checked(tiles))
    }

    /// Fails unless every index of `tiles` addresses a weight.
    pub(crate) fn check_tiles(&self, tiles: &[u32]) -> Result<(), Error> {
        let len = self.weights.as_ref().len();
        if tiles.iter().all(|&t| (t as usize) < len) {
            Ok(())
        } else {
            Err(Error::InvalidParameter {
                name: "features",
                expected: "tile indices below the weight-table size",
            })
        }
    }

    /// [`LinearQ::value`] for indices already checked by [`LinearQ::check_tiles`].
    #[inline]
    pub(crate) fn value_of_checked(&self, tiles: &[u32]) -> f64 {
        let w = self.weights.as_ref();
        tiles.iter().map(|&t| w[t as usize]).sum()
    }

    /// The weights.
    pub fn weights(&self) -> &[f64] {
        self.weights.as_ref()
    }

    /// The weights, mutably (the learner updates them in place).
    pub(crate) fn weights_mut(&mut self) -> &mut [f64] {
        self.weights.as_mut()
    }

    /// The storage back.
    pub fn into_inner(self) -> W {
        self.weights
    }
}

fn check_size(len: usize) -> Result<(), Error> {
    if len == 0 || len >= u32::MAX as usize {
        Err(Error::InvalidParameter {
            name: "weights",
            expected: "1 to u32::MAX - 1 weights",
        })
    } else {
        Ok(())
    }
}

/// The largest `hash_bits` a Q-function shape (and a snapshot) may carry (that of [`crate::tiles::HashedTiles`]).
pub const MAX_HASH_BITS: u32 = 32;

/// The most state variables a Q-function shape (and so a snapshot, a mapping, a frozen
/// source) can describe: 32,
/// enough for Keepaway 6v5 (31 variables) as a source. A joint tiling holds fewer
/// ([`crate::tiles::MAX_COORDINATES`] − 2 with one int), so a joint-layout source with more inputs is
/// rejected when it is evaluated; a per-variable layout has no such limit.
pub const MAX_INPUTS: usize = 32;

/// How a Q-function's tile coder groups the state variables.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum TileLayout {
    /// All variables tiled together ([`crate::tiles::JointTiling`]); ints `[action]`.
    Joint = 0,
    /// Each variable tiled alone ([`crate::tiles::PerVariableTiling`]); ints
    /// `[action, variable]`.
    PerVariable = 1,
}

/// Everything needed to rebuild a trained linear Q-function's features, besides its
/// weights: the tile coder and the action count.
///
/// Two shapes are equal when they describe the same Q-function: every field, and the tile
/// widths in use ([`QMeta::used_tile_widths`]); entries past `num_inputs` are ignored
/// (a decoded snapshot holds 0 there, [`JointFeatures::meta`] 1).
#[derive(Debug, Clone, Copy)]
pub struct QMeta {
    /// Number of actions, `1..=MAX_ACTIONS`.
    pub num_actions: u32,
    /// Tilings (per variable for [`TileLayout::PerVariable`]).
    pub num_tilings: u32,
    /// The tile layout.
    pub layout: TileLayout,
    /// log2 of the weight count; indices come from [`crate::tiles::HashedTiles`].
    pub hash_bits: u32,
    /// Number of state variables, `1..=MAX_INPUTS`.
    pub num_inputs: u32,
    /// Tile width of each variable, in the variable's own unit (only the first
    /// `num_inputs` are used): a state variable `x_i` enters the tile coder as
    /// `x_i / tile_widths[i]`.
    pub tile_widths: [f64; MAX_INPUTS],
}

impl PartialEq for QMeta {
    fn eq(&self, other: &Self) -> bool {
        self.num_actions == other.num_actions
            && self.num_tilings == other.num_tilings
            && self.layout == other.layout
            && self.hash_bits == other.hash_bits
            && self.num_inputs == other.num_inputs
            && self.used_tile_widths() == other.used_tile_widths()
    }
}

impl QMeta {
    /// Active tiles per action: `num_tilings` for a joint layout, `num_tilings ·
    /// num_inputs` per variable.
    pub fn tiles_per_action(&self) -> usize {
        match self.layout {
            TileLayout::Joint => self.num_tilings as usize,
            TileLayout::PerVariable => self.num_tilings as usize * self.num_inputs as usize,
        }
    }

    /// Number of weights, `2^hash_bits`.
    pub fn num_weights(&self) -> usize {
        1usize << self.hash_bits
    }

    /// The tile widths in use: the first `num_inputs` entries of
    /// [`QMeta::tile_widths`] (all of them if `num_inputs` exceeds [`MAX_INPUTS`]).
    pub fn used_tile_widths(&self) -> &[f64] {
        usize::try_from(self.num_inputs)
            .ok()
            .and_then(|n| self.tile_widths.get(..n))
            .unwrap_or(&self.tile_widths)
    }

    /// `2^hash_bits` if that fits a `usize`, otherwise `None`. Unlike
    /// [`QMeta::num_weights`], this never overflows, whatever `hash_bits` holds.
    pub fn checked_num_weights(&self) -> Option<usize> {
        1usize.checked_shl(self.hash_bits)
    }

    /// Checks every field against its documented range (the ranges of the snapshot format,
    /// [`crate::snapshot`]). Entries of `tile_widths` past `num_inputs` are not looked at.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] whose `name` is the first field out of range:
    /// `num_actions` (`1..=MAX_ACTIONS`), `num_inputs` (`1..=MAX_INPUTS`), `num_tilings`
    /// (at least 1, and for a per-variable layout `num_tilings · num_inputs` must fit a
    /// `usize`), `hash_bits` (`1..=32`, and `2^hash_bits` must fit a `usize`) or
    /// `tile_widths` (a width that is NaN, infinite, zero or negative; its index is
    /// [`QMeta::first_invalid_width`]).
    pub fn validate(&self) -> Result<(), Error> {
        let in_range =
            |value: u32, max: usize| usize::try_from(value).is_ok_and(|v| (1..=max).contains(&v));
        let tiles_fit = match self.layout {
            TileLayout::Joint => usize::try_from(self.num_tilings).is_ok(),
            TileLayout::PerVariable => usize::try_from(self.num_tilings)
                .ok()
                .and_then(|t| t.checked_mul(self.num_inputs as usize))
                .is_some(),
        };
        let rules = [
            (
                in_range(self.num_actions, MAX_ACTIONS),
                "num_actions",
                "1..=MAX_ACTIONS actions",
            ),
            (
                in_range(self.num_inputs, MAX_INPUTS),
                "num_inputs",
                "1..=MAX_INPUTS inputs",
            ),
            (
                self.num_tilings != 0 && tiles_fit,
                "num_tilings",
                "at least 1 tiling, and tilings times inputs within usize",
            ),
            (
                (1..=MAX_HASH_BITS).contains(&self.hash_bits)
                    && self.checked_num_weights().is_some(),
                "hash_bits",
                "1..=32 bits whose table size fits usize",
            ),
            (
                self.first_invalid_width().is_none(),
                "tile_widths",
                "finite tile widths > 0",
            ),
        ];
        match rules.iter().find(|(ok, _, _)| !ok) {
            Some(&(_, name, expected)) => Err(Error::InvalidParameter { name, expected }),
            None => Ok(()),
        }
    }

    /// The index of the first used tile width that is NaN, infinite, zero or negative.
    pub fn first_invalid_width(&self) -> Option<usize> {
        self.used_tile_widths()
            .iter()
            .position(|w| !(w.is_finite() && *w > 0.0))
    }
}

/// The tile coder of a joint tiling over scaled state variables: variable `i` enters as
/// `x_i / widths[i]`, and the tiles of action `a` are those of the ints `[a]` over
/// `indexer` (the layout of [`TileLayout::Joint`]).
///
/// It remembers the previous state's tiles ([`TileMemo`]), so that over
/// [`HashedTiles`] the tilings whose coordinates did not move are not hashed again; the
/// tiles are the same as without it.
#[derive(Debug, Clone)]
pub struct JointFeatures<I> {
    tiling: JointTiling,
    indexer: I,
    memo: TileMemo,
    num_actions: usize,
    num_inputs: usize,
    widths: [f64; MAX_INPUTS],
}

impl<I: TileIndexer> JointFeatures<I> {
    /// `num_tilings` joint tilings of the variables scaled by `widths` (units of each
    /// variable per tile), for `num_actions` actions.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for 0 tilings, 0 or more than [`MAX_ACTIONS`] actions,
    /// no widths or more than [`MAX_INPUTS`], or a width that is not finite and positive.
    pub fn new(
        num_tilings: u32,
        num_actions: usize,
        widths: &[f64],
        indexer: I,
    ) -> Result<Self, Error> {
        if !(1..=MAX_ACTIONS).contains(&num_actions) {
            return Err(Error::InvalidParameter {
                name: "num_actions",
                expected: "1..=MAX_ACTIONS actions",
            });
        }
        if !(1..=MAX_INPUTS).contains(&widths.len())
            || widths.iter().any(|w| !(w.is_finite() && *w > 0.0))
        {
            return Err(Error::InvalidParameter {
                name: "tile widths",
                expected: "1..=MAX_INPUTS finite widths > 0",
            });
        }
        let mut w = [1.0; MAX_INPUTS];
        w[..widths.len()].copy_from_slice(widths);
        Ok(Self {
            tiling: JointTiling::new(num_tilings)?,
            indexer,
            memo: TileMemo::new(),
            num_actions,
            num_inputs: widths.len(),
            widths: w,
        })
    }

    /// The tile index source.
    pub fn indexer(&self) -> &I {
        &self.indexer
    }

    /// The tile width of each variable.
    pub fn widths(&self) -> &[f64] {
        &self.widths[..self.num_inputs]
    }
}

impl JointFeatures<HashedTiles> {
    /// The shape of a Q-function learnt over these features, for freezing it as a
    /// transfer source ([`crate::transfer::FrozenQ`]) or saving it
    /// ([`crate::snapshot`]).
    pub fn meta(&self) -> QMeta {
        QMeta {
            num_actions: self.num_actions as u32,
            num_tilings: self.tiling.num_tilings(),
            layout: TileLayout::Joint,
            hash_bits: self.indexer.bits(),
            num_inputs: self.num_inputs as u32,
            tile_widths: self.widths,
        }
    }
}

impl<I: TileIndexer> Features<[f64]> for JointFeatures<I> {
    fn num_actions(&self) -> usize {
        self.num_actions
    }

    fn tiles_per_action(&self) -> usize {
        self.tiling.num_tilings() as usize
    }

    fn write(&mut self, x: &[f64], out: &mut [u32]) -> Result<(), Error> {
        check_len("state", self.num_inputs, x.len())?;
        let mut scaled = [0.0; MAX_INPUTS];
        for ((s, v), w) in scaled.iter_mut().zip(x).zip(&self.widths) {
            *s = v / w;
        }
        self.indexer.joint_action_tiles_memo(
            self.tiling.num_tilings(),
            &scaled[..self.num_inputs],
            self.num_actions,
            &mut self.memo,
            out,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_equal_whatever_the_unused_widths_hold() {
        let a = JointFeatures::new(14, 3, &[0.2, 0.01], HashedTiles::new(10).unwrap())
            .unwrap()
            .meta();
        let mut b = a;
        b.tile_widths[2..].fill(0.0);
        assert_eq!(a, b);
        b.tile_widths[1] = 0.02;
        assert_ne!(a, b);
        let mut c = a;
        c.num_inputs = 3;
        assert_ne!(a, c);
    }
}
