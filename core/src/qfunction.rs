//! Linear action values over tiles.

use crate::error::Error;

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
        crate::error::check_finite("weights", weights.as_ref())?;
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
