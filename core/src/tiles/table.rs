//! [`TabulatedTiles`]: [`HashedTiles`] with the per-variable tiles of a fixed shape read
//! from a table.

use super::{HashedTiles, TileIndexer, check_feature_output, fast, quantize};
use crate::error::{Error, check_len};

/// [`HashedTiles`] whose per-variable tiles for `num_vars` variables, `num_actions`
/// actions and `num_tilings` tilings, at coordinates below `coords`, come from caller
/// storage.
///
/// In a [`super::PerVariableTiling`] of `n` tilings, variable `v`'s tiling `t` has the
/// one coordinate `⌊(q + t) / n⌋` of the quantised `q = ⌊x · n⌋`: writing `q = c·n + r`
/// (`0 ≤ r < n`), tilings `t < n − r` sit at `c` and the others at `c + 1`. So the hashed
/// index of (tiling, coordinate, action, variable) is all a decision needs, and for
/// coordinates in `0..coords` [`TabulatedTiles`] computes each once, when it is built. The
/// tiles of a variable are then two copies from the rows of `c` and `c + 1` instead of
/// `n` hash chains per action. Other shapes, and values whose coordinates fall outside the
/// table, are hashed as [`HashedTiles`] does, so the indices are always its indices
/// (`tests/tabulated_tiles.rs`).
///
/// Keepaway 6v5 (31 variables, 6 actions, 32 tilings) with coordinates `0..19` (values up
/// to 18 tile widths) takes 31 × 19 × 6 × 32 `u32`s (452 KB).
#[derive(Debug, Clone)]
pub struct TabulatedTiles<S> {
    hashed: HashedTiles,
    num_tilings: u32,
    num_vars: usize,
    num_actions: usize,
    coords: usize,
    /// `indices[((v · coords + c) · num_actions + a) · num_tilings + t]`.
    indices: S,
}

impl<S: AsRef<[u32]> + AsMut<[u32]>> TabulatedTiles<S> {
    /// Indices of storage the table needs: `num_vars · coords · num_actions ·
    /// num_tilings`; `None` on overflow.
    pub fn storage_len(
        num_tilings: u32,
        num_vars: usize,
        num_actions: usize,
        coords: usize,
    ) -> Option<usize> {
        num_vars
            .checked_mul(coords)?
            .checked_mul(num_actions)?
            .checked_mul(num_tilings as usize)
    }

    /// Tabulates the per-variable tiles of `hashed` for the shape given and every value
    /// whose coordinates are in `0..coords` (values in `[0, coords − 1)` tile widths).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for 0 tilings, variables or actions, fewer than 2
    /// coordinates, or a table whose size overflows; [`Error::LengthMismatch`] unless
    /// `indices` has [`TabulatedTiles::storage_len`] entries.
    pub fn new(
        hashed: HashedTiles,
        num_tilings: u32,
        num_vars: usize,
        num_actions: usize,
        coords: usize,
        mut indices: S,
    ) -> Result<Self, Error> {
        if num_tilings == 0 || num_vars == 0 || num_actions == 0 || coords < 2 {
            return Err(Error::InvalidParameter {
                name: "tabulated tiles shape",
                expected: "at least 1 tiling, variable and action, and 2 coordinates",
            });
        }
        let len = Self::storage_len(num_tilings, num_vars, num_actions, coords)
            .filter(|_| i64::try_from(coords).is_ok())
            .ok_or(Error::InvalidParameter {
                name: "tabulated tiles shape",
                expected: "a table whose size fits usize",
            })?;
        check_len("tabulated tiles storage", len, indices.as_ref().len())?;
        let n = num_tilings as usize;
        let row = num_actions * n;
        for (vc, out) in indices.as_mut().chunks_exact_mut(row).enumerate() {
            let (v, c) = (vc / coords, vc % coords);
            // `q = c · n`: every tiling's coordinate is `c`.
            fast::for_each_quantized_variable_action_tile(
                hashed.bits(),
                num_tilings,
                (c * n) as i64,
                v,
                num_actions,
                |a, t, i| out[a * n + t] = i,
            );
        }
        Ok(Self {
            hashed,
            num_tilings,
            num_vars,
            num_actions,
            coords,
            indices,
        })
    }
}

impl<S: AsRef<[u32]> + AsMut<[u32]>> TileIndexer for TabulatedTiles<S> {
    fn table_size(&self) -> usize {
        self.hashed.table_size()
    }

    /// Never fails.
    fn index(&mut self, coords: &[i64]) -> Result<u32, Error> {
        self.hashed.index(coords)
    }

    fn joint_tiles(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        ints: &[i64],
        out: &mut [u32],
    ) -> Result<(), Error> {
        self.hashed.joint_tiles(num_tilings, floats, ints, out)
    }

    fn joint_action_tiles(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        num_actions: usize,
        out: &mut [u32],
    ) -> Result<(), Error> {
        self.hashed
            .joint_action_tiles(num_tilings, floats, num_actions, out)
    }

    /// [`HashedTiles`]'s indices, read from the table for the tabulated shape.
    fn per_variable_action_tiles(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        num_actions: usize,
        out: &mut [u32],
    ) -> Result<(), Error> {
        if num_tilings != self.num_tilings
            || floats.len() != self.num_vars
            || num_actions != self.num_actions
        {
            return self
                .hashed
                .per_variable_action_tiles(num_tilings, floats, num_actions, out);
        }
        let n = num_tilings as usize;
        let per_action = n * floats.len();
        check_feature_output(num_actions, per_action, out.len())?;
        let table = self.indices.as_ref();
        let row = num_actions * n;
        for (v, &x) in floats.iter().enumerate() {
            let mut q = [0i64; 1];
            quantize(num_tilings, &[x], &mut q)?;
            let (c, r) = (
                q[0].div_euclid(n as i64),
                q[0].rem_euclid(n as i64) as usize,
            );
            match usize::try_from(c) {
                Ok(c) if c + 1 < self.coords => {
                    let low = (v * self.coords + c) * row;
                    let high = low + row;
                    for a in 0..num_actions {
                        let dst = &mut out[a * per_action + v * n..][..n];
                        let split = n - r;
                        dst[..split].copy_from_slice(&table[low + a * n..][..split]);
                        dst[split..].copy_from_slice(&table[high + a * n + split..][..r]);
                    }
                }
                _ => fast::for_each_quantized_variable_action_tile(
                    self.hashed.bits(),
                    num_tilings,
                    q[0],
                    v,
                    num_actions,
                    // `a · per_action + v · n + t < num_actions · per_action == out.len()`.
                    |a, t, i| out[a * per_action + v * n + t] = i,
                ),
            }
        }
        Ok(())
    }
}
